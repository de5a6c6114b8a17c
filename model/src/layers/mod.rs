//! Layers with paired forward/backward passes over row-major slices (llm.c shape).

mod attention;
mod dropout;
mod embedding;
#[cfg(test)]
pub(crate) mod grad_check;
mod layer_norm;
mod linear;
mod relu;

pub use attention::{AttnDropout, CausalSelfAttention, MASK_VALUE};
pub use dropout::{Dropout, DropoutKey};
pub use embedding::Embedding;
pub use layer_norm::{LN_EPS, LayerNorm};
pub use linear::Linear;
pub use relu::{relu_backward, relu_forward};
