//! Probabilistic movement primitives (paper §II-A–D, DESIGN §5.1).
