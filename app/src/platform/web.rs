//! Browser platform code.
