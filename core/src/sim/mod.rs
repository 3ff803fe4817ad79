//! IMU simulator with known truth.
