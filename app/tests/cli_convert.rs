//! `imulab convert`: every input form against rotations known in closed form, the JSON layout
//! (`Representations`), and one-line errors with a non-zero exit.

use std::process::Command;

fn convert(args: &[&str]) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_imulab"))
        .arg("convert")
        .args(args)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "imulab convert {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

fn matrix(json: &serde_json::Value, key: &str) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    for (r, row) in m.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = json[key][r][c].as_f64().expect("number");
        }
    }
    m
}

fn assert_matrix(got: [[f64; 3]; 3], want: [[f64; 3]; 3]) {
    for r in 0..3 {
        for c in 0..3 {
            assert!(
                (got[r][c] - want[r][c]).abs() < 1e-12,
                "{got:?} != {want:?}"
            );
        }
    }
}

/// Rz(90°): body x → earth y, body y → earth −x.
const RZ90: [[f64; 3]; 3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];

#[test]
fn every_input_form_gives_the_same_rotation() {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let half_pi = format!("0,0,{}", std::f64::consts::FRAC_PI_2);
    for args in [
        vec!["--quat", &*format!("{h},0,0,{h}")],
        vec!["--matrix", "0,-1,0,1,0,0,0,0,1"],
        vec!["--euler", "ZYX:90,0,0"],
        vec!["--euler", "ZYX:90,0,0", "--extrinsic"],
        vec!["--euler", "ZXZ:30,0,60"],
        vec!["--axis-angle", "0,0,5,90"],
        vec!["--rotvec", &half_pi],
    ] {
        let json = convert(&args);
        assert_matrix(matrix(&json, "earth_from_body"), RZ90);
        let t = matrix(&json, "body_from_earth");
        assert_matrix(
            [
                [t[0][0], t[1][0], t[2][0]],
                [t[0][1], t[1][1], t[2][1]],
                [t[0][2], t[1][2], t[2][2]],
            ],
            RZ90,
        );
        assert!((json["axis_angle"]["angle_deg"].as_f64().expect("angle") - 90.0).abs() < 1e-9);
    }
}

#[test]
fn the_json_has_every_representation() {
    let json = convert(&["--euler", "ZYX:30,-20,10"]);
    for key in [
        "quaternion_wxyz",
        "earth_from_body",
        "body_from_earth",
        "axis_angle",
        "rotation_vector_rad",
        "euler_deg",
        "gimbal_lock",
    ] {
        assert!(json.get(key).is_some(), "{key} missing: {json}");
    }
    for kind in ["intrinsic", "extrinsic"] {
        for seq in [
            "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ",
        ] {
            assert_eq!(
                json["euler_deg"][kind][seq].as_array().map(Vec::len),
                Some(3)
            );
            assert!(json["gimbal_lock"][kind][seq].is_boolean());
        }
    }
    let zyx = &json["euler_deg"]["intrinsic"]["ZYX"];
    for (i, want) in [30.0, -20.0, 10.0].into_iter().enumerate() {
        assert!(
            (zyx[i].as_f64().expect("angle") - want).abs() < 1e-9,
            "{zyx}"
        );
    }
    // Extrinsic XYZ (c, b, a) is the same rotation as intrinsic ZYX (a, b, c).
    let xyz = &json["euler_deg"]["extrinsic"]["XYZ"];
    for (i, want) in [10.0, -20.0, 30.0].into_iter().enumerate() {
        assert!(
            (xyz[i].as_f64().expect("angle") - want).abs() < 1e-9,
            "{xyz}"
        );
    }
    // Canonical sign: w ≥ 0.
    assert!(json["quaternion_wxyz"][0].as_f64().expect("w") >= 0.0);
}

#[test]
fn gimbal_lock_is_flagged_not_nan() {
    let json = convert(&["--euler", "ZYX:10,90,20"]);
    assert_eq!(json["gimbal_lock"]["intrinsic"]["ZYX"], true);
    let zyx = &json["euler_deg"]["intrinsic"]["ZYX"];
    assert!(
        (zyx[1].as_f64().expect("pitch") - 90.0).abs() < 1e-6,
        "{zyx}"
    );
    assert!(
        zyx[2].as_f64().expect("third angle").abs() < 1e-9,
        "third angle is 0: {zyx}"
    );
}

#[test]
fn bad_input_is_a_one_line_error_with_a_non_zero_exit() {
    for args in [
        vec![],
        vec!["--quat", "1,0,0"],
        vec!["--quat", "1,0,0,zero"],
        vec!["--quat", "NaN,0,0,0"],
        vec!["--matrix", "1,0,0,0,1,0,0,0,1.1"],
        vec!["--euler", "ABC:1,2,3"],
        vec!["--euler", "ZYX:1,2"],
        vec!["--axis-angle", "0,0,0,30"],
        vec!["--quat", "1,0,0,0", "--rotvec", "0,0,1"],
        vec!["--extrinsic"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_imulab"))
            .arg("convert")
            .args(&args)
            .output()
            .expect("runs");
        assert!(!out.status.success(), "{args:?} should fail");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}
