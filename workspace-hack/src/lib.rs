//! No code: see this crate's Cargo.toml. Depended on by the packages built on their own
//! (nhwmm-tools, nhwmm-py) so that their dependencies get the features that the
//! workspace's test build gives them, and are compiled once.
