//! The browser entry of imulab (wasm32 only; empty elsewhere).
