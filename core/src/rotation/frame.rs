//! The frame rotations of NXP's Sensor Fusion Library user guide, section 10.1 (Euler angles and
//! rotation matrices): `C` matrices map earth coordinates to body coordinates,
//! `A_body = C·A_earth` (Eqn. 4) — they are *passive* (frame) rotations, the transposes of the
//! active rotations used everywhere else in imulab.
//!
//! For intrinsic Z-Y-X angles (ψ yaw, θ pitch, Φ roll):
//! `C_RPY = C_Φ·C_θ·C_ψ` (Eqn. 24) is `body_from_earth`, and its transpose
//! `C_YPR = C_ψᵀ·C_θᵀ·C_Φᵀ` (Eqn. 25, written there with the same symbols) is `earth_from_body`
//! `= Rz(ψ)·Ry(θ)·Rx(Φ)`.

/// `C(ψ)`, frame rotation about z (Eqn. 7): `[[c, s, 0], [−s, c, 0], [0, 0, 1]]`.
pub fn frame_rotation_z(psi_rad: f64) -> [[f64; 3]; 3] {
    let (s, c) = psi_rad.sin_cos();
    [[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]
}

/// `C(θ)`, frame rotation about y (Eqn. 17): `[[c, 0, −s], [0, 1, 0], [s, 0, c]]`.
pub fn frame_rotation_y(theta_rad: f64) -> [[f64; 3]; 3] {
    let (s, c) = theta_rad.sin_cos();
    [[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]]
}

/// `C(Φ)`, frame rotation about x (Eqn. 23): `[[1, 0, 0], [0, c, s], [0, −s, c]]`.
pub fn frame_rotation_x(phi_rad: f64) -> [[f64; 3]; 3] {
    let (s, c) = phi_rad.sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]]
}

/// Transpose of a row-major 3×3 matrix (the inverse of a rotation matrix).
pub fn transpose(m: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|r| std::array::from_fn(|c| m[c][r]))
}

/// `C_RPY = C_Φ·C_θ·C_ψ` (Eqn. 24): `body_from_earth` for intrinsic Z-Y-X (ψ, θ, Φ).
pub fn c_rpy(psi_rad: f64, theta_rad: f64, phi_rad: f64) -> [[f64; 3]; 3] {
    let m = super::ops::matrix_product(&frame_rotation_y(theta_rad), &frame_rotation_z(psi_rad));
    super::ops::matrix_product(&frame_rotation_x(phi_rad), &m)
}

/// `C_YPR = C_RPYᵀ` (Eqn. 25): `earth_from_body = Rz(ψ)·Ry(θ)·Rx(Φ)`.
pub fn c_ypr(psi_rad: f64, theta_rad: f64, phi_rad: f64) -> [[f64; 3]; 3] {
    transpose(&c_rpy(psi_rad, theta_rad, phi_rad))
}
