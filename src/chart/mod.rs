//! Stability charts (issue 12): curves of special points in a second model parameter.

pub mod fold_curve;
