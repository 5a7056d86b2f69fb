//! Neural-network building blocks on ndarray. Every layer's matrix product goes through
//! `linear::matmul_into` (the `gemm` crate's kernel, rows split over the rayon pool), or for a
//! layer's constant weights `weight::Weight`, which adds packed kernels (`panels`: `few_rows` with
//! AVX-512, `avx2_panels`; `amx`), chosen for the whole process by `kernel_path`. Outside nn,
//! the model's encoder (per-window assembly), the resampler and the mel spectrogram split their own
//! loops over rayon too.

pub mod activation;
pub mod amx;
pub mod attention;
pub mod avx2_panels;
pub mod conv1d;
pub mod few_rows;
pub mod hot_workers;
pub mod kernel_path;
pub mod linear;
pub mod norm;
pub mod panels;
pub mod simd;
pub mod weight;

pub use conv1d::Conv1d;
pub use kernel_path::KernelPath;
pub use linear::{matmul_into, Linear};
pub use norm::{ChannelAffine, LayerNorm};
pub use weight::Weight;
