//! Neural-network building blocks on ndarray. Every layer's matrix product goes through
//! `matmul::matmul_into` (the `gemm` crate's kernel, rows split over the rayon pool), or for a
//! layer's constant weights `weight::Weight`, which adds packed kernels (`panels`: `few_rows` with
//! AVX-512, `avx2_panels`; `amx`; `f16_rows` for f16 weights read in place), chosen for the whole process by `kernel_path`. Outside nn,
//! the model's encoder (per-window assembly), the resampler and the mel spectrogram split their own
//! loops over rayon too.

pub(crate) mod activation;
pub(crate) mod amx;
pub(crate) mod attention;
pub(crate) mod avx2_panels;
pub(crate) mod conv1d;
pub(crate) mod f16_rows;
pub(crate) mod few_rows;
pub(crate) mod hot_workers;
pub mod kernel_path;
pub(crate) mod linear;
pub(crate) mod matmul;
pub(crate) mod norm;
pub(crate) mod panel_kernel;
pub(crate) mod panels;
pub(crate) mod simd;
pub(crate) mod weight;

pub(crate) use conv1d::Conv1d;
pub use kernel_path::KernelPath;
pub(crate) use linear::Linear;
pub(crate) use norm::{ChannelAffine, LayerNorm};
pub(crate) use weight::Weight;
