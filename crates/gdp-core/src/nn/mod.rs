//! Neural-network building blocks on ndarray. These are the only modules that know about rayon:
//! every layer above them is written in terms of batched matrix products.

pub mod activation;
pub mod attention;
pub mod conv1d;
pub mod linear;
pub mod norm;

pub use conv1d::Conv1d;
pub use linear::{matmul_into, Linear};
pub use norm::{ChannelAffine, LayerNorm};
