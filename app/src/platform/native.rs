//! Native (desktop) platform code.
