//! placeholder
mod layers;
mod matmul;
mod scalar;
