//! placeholder
mod batch;
mod config;
mod decision_transformer;
mod error;
mod layers;
mod loss;
mod matmul;
mod params;
mod prompt;
mod scalar;
mod tokens;
mod workspace;
#[cfg(test)]
mod model_tests;
mod synthetic;
