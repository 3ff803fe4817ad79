//! PJRC `MotionCal`'s 68-byte calibration packet ("Send Cal") and the device's `Cal1:` / `Cal2:`
//! echo lines that confirm it.
//!
//! ## Layout (verified against the public sources)
//!
//! - PJRC `MotionCal` `rawdata.c`, `send_calibration()` (github.com/PaulStoffregen/MotionCal):
//!   writes the packet below with zero accelerometer and gyroscope offsets, its hard iron `V`,
//!   field strength `B` and inverse soft-iron matrix `invW` (diagonal first, then `[0][1]`,
//!   `[0][2]`, `[1][2]`), each float "LSB first"; the CRC covers bytes 0–65 and is stored low
//!   byte first.
//! - Adafruit `Adafruit_Sensor_Calibration` (`Adafruit_Sensor_Calibration_EEPROM.cpp`,
//!   `saveCalibration` / `loadCalibration`, and `Adafruit_Sensor_Calibration.cpp`,
//!   `crc16_update`): the same 68 bytes stored in EEPROM; a packet is accepted when the CRC run
//!   over all 68 bytes is 0 and the header is `0x75 0x54`; `calibrate()` subtracts
//!   `accel_zerog` from `acceleration` (m/s²), `gyro_zerorate` from `gyro` (rad/s, Adafruit's
//!   unified sensor units) and applies `mag_softiron · (m − mag_hardiron)` to `magnetic` (µT).
//!
//! | bytes | content |
//! |---|---|
//! | 0–1 | header `117, 84` (`0x75 0x54`, "uT") |
//! | 2–13 | accelerometer offsets x, y, z (f32) |
//! | 14–25 | gyroscope offsets x, y, z (f32) |
//! | 26–37 | magnetometer hard iron x, y, z (f32, µT) |
//! | 38–41 | field strength (f32, µT) |
//! | 42–65 | soft iron `xx, yy, zz, xy, xz, yz` (f32; symmetric, so 6 unique entries) |
//! | 66–67 | CRC-16, low byte first |
//!
//! Every float is IEEE-754 binary32, little-endian. The CRC is CRC-16/MODBUS: reflected
//! polynomial `0xA001` (`x¹⁶ + x¹⁵ + x² + 1`, normal form `0x8005`), initial value `0xFFFF`,
//! no final XOR, over bytes 0–65 (check value for ASCII `123456789`: `0x4B37`).
//!
//! ## Echo
//!
//! Firmware that accepts the packet prints it back, as in PJRC's and Adafruit's calibration
//! sketches: `Cal1:` followed by 10 comma-separated numbers (accelerometer offsets,
//! gyroscope offsets, hard iron, field strength) and `Cal2:` followed by the 9 soft-iron
//! entries row by row. `MotionCal` (`rawdata.c`, `cal1_data` / `cal2_data` / `is_float_ok`)
//! counts the calibration as confirmed once both lines match what it sent, each value within
//! `0.0001 + 0.00003·|sent|`.
//!
//! The magnetometer values of the packet are in µT for `MotionCal` and Adafruit's library; a
//! calibration of raw counts is written as it is (the firmware must then apply it to counts).

// Bytes from the device reach this module: no indexing, which could panic on a short or hostile
// packet; tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

use thiserror::Error;

/// Length of the packet, bytes.
pub const MOTIONCAL_PACKET_LEN: usize = 68;

/// The packet's two header bytes, `117, 84` (`0x75 0x54`).
pub const MOTIONCAL_HEADER: [u8; 2] = [117, 84];

/// `MotionCal`'s echo tolerance: a value confirms when `|echoed − sent| ≤ ABS + REL·|sent|`.
pub const ECHO_TOLERANCE_ABS: f32 = 0.0001;

/// Relative part of [`ECHO_TOLERANCE_ABS`]'s rule.
pub const ECHO_TOLERANCE_REL: f32 = 0.000_03;

/// The contents of a `MotionCal` calibration packet.
///
/// Model: `m_cal = soft_iron · (m_raw − mag_hard_iron_ut)`, `accel_cal = accel − accel_offset`,
/// `gyro_cal = gyro − gyro_offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionCalPacket {
    /// Accelerometer zero-g offsets, m/s² (Adafruit's `accel_zerog`; `MotionCal` sends 0).
    pub accel_offset_m_s2: [f32; 3],
    /// Gyroscope zero-rate offsets, rad/s (Adafruit's `gyro_zerorate`; `MotionCal` sends 0).
    pub gyro_offset_rad_s: [f32; 3],
    /// Magnetometer hard-iron offset, µT.
    pub mag_hard_iron_ut: [f32; 3],
    /// Field strength `B`, µT (the length of `m_cal`).
    pub field_strength_ut: f32,
    /// Soft-iron matrix, row-major, symmetric. Only the upper triangle (`xx, yy, zz, xy, xz,
    /// yz`) is encoded; decoding fills both triangles from it.
    pub soft_iron: [[f32; 3]; 3],
}

impl Default for MotionCalPacket {
    /// No correction: zero offsets, identity soft iron, field 50 µT (`MotionCal`'s start value).
    fn default() -> Self {
        Self {
            accel_offset_m_s2: [0.0; 3],
            gyro_offset_rad_s: [0.0; 3],
            mag_hard_iron_ut: [0.0; 3],
            field_strength_ut: 50.0,
            soft_iron: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        }
    }
}

impl MotionCalPacket {
    /// The 16 floats in packet order.
    fn floats(&self) -> [f32; 16] {
        let [a, g, h] = [
            self.accel_offset_m_s2,
            self.gyro_offset_rad_s,
            self.mag_hard_iron_ut,
        ];
        let s = &self.soft_iron;
        [
            a[0],
            a[1],
            a[2],
            g[0],
            g[1],
            g[2],
            h[0],
            h[1],
            h[2],
            self.field_strength_ut,
            s[0][0],
            s[1][1],
            s[2][2],
            s[0][1],
            s[0][2],
            s[1][2],
        ]
    }

    fn from_floats(f: &[f32; 16]) -> Self {
        let [xx, yy, zz, xy, xz, yz] = [f[10], f[11], f[12], f[13], f[14], f[15]];
        Self {
            accel_offset_m_s2: [f[0], f[1], f[2]],
            gyro_offset_rad_s: [f[3], f[4], f[5]],
            mag_hard_iron_ut: [f[6], f[7], f[8]],
            field_strength_ut: f[9],
            soft_iron: [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]],
        }
    }

    /// The 10 values a `Cal1:` echo of this packet carries (offsets, hard iron, field).
    pub fn cal1_values(&self) -> [f32; 10] {
        let f = self.floats();
        [f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8], f[9]]
    }

    /// The 9 values a `Cal2:` echo of this packet carries (soft iron row by row, symmetric).
    pub fn cal2_values(&self) -> [f32; 9] {
        let s = Self::from_floats(&self.floats()).soft_iron;
        [
            s[0][0], s[0][1], s[0][2], s[1][0], s[1][1], s[1][2], s[2][0], s[2][1], s[2][2],
        ]
    }
}

/// Why bytes are not a valid `MotionCal` calibration packet.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum PacketError {
    /// Not 68 bytes.
    #[error("a MotionCal calibration packet is {expected} bytes, got {got}")]
    WrongLength {
        /// 68.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// The first two bytes are not `117, 84`.
    #[error("bad MotionCal packet header {got:02X?} (expected [75, 54])")]
    BadHeader {
        /// The two bytes found.
        got: [u8; 2],
    },
    /// The stored CRC does not match the contents.
    #[error("MotionCal packet CRC mismatch: stored {stored:#06x}, computed {computed:#06x}")]
    BadCrc {
        /// CRC in bytes 66–67.
        stored: u16,
        /// CRC-16/MODBUS of bytes 0–65.
        computed: u16,
    },
    /// An echo line's numbers could not be read.
    #[error("bad {prefix} echo line: {reason}")]
    BadEcho {
        /// `"Cal1:"` or `"Cal2:"`.
        prefix: &'static str,
        /// What was wrong.
        reason: String,
    },
}

/// CRC-16/MODBUS (reflected polynomial `0xA001`, initial `0xFFFF`, no final XOR) of `bytes`,
/// as `MotionCal`'s `crc16` and Adafruit's `crc16_update` compute it byte by byte. Running it
/// over a whole valid packet (CRC included, low byte first) gives 0.
pub fn crc16_modbus(bytes: &[u8]) -> u16 {
    let mut crc: u16 = 0xFFFF;
    for &b in bytes {
        crc ^= u16::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xA001
            } else {
                crc >> 1
            };
        }
    }
    crc
}

/// Encodes a packet: header, 16 little-endian f32, CRC-16/MODBUS of bytes 0–65 low byte first.
pub fn encode_motioncal_packet(packet: &MotionCalPacket) -> [u8; MOTIONCAL_PACKET_LEN] {
    let mut out = [0_u8; MOTIONCAL_PACKET_LEN];
    out[..2].copy_from_slice(&MOTIONCAL_HEADER);
    for (chunk, value) in out[2..66].chunks_exact_mut(4).zip(packet.floats()) {
        chunk.copy_from_slice(&value.to_le_bytes());
    }
    let crc = crc16_modbus(&out[..66]);
    out[66..].copy_from_slice(&crc.to_le_bytes());
    out
}

/// Decodes a packet, checking its length (68), header and CRC. Never panics; any bytes give a
/// packet or a [`PacketError`]. Floats are returned as stored (even NaN).
pub fn decode_motioncal_packet(bytes: &[u8]) -> Result<MotionCalPacket, PacketError> {
    let Ok(bytes) = <&[u8; MOTIONCAL_PACKET_LEN]>::try_from(bytes) else {
        return Err(PacketError::WrongLength {
            expected: MOTIONCAL_PACKET_LEN,
            got: bytes.len(),
        });
    };
    let header = [bytes[0], bytes[1]];
    if header != MOTIONCAL_HEADER {
        return Err(PacketError::BadHeader { got: header });
    }
    let stored = u16::from_le_bytes([bytes[66], bytes[67]]);
    let computed = crc16_modbus(&bytes[..66]);
    if stored != computed {
        return Err(PacketError::BadCrc { stored, computed });
    }
    let mut floats = [0.0_f32; 16];
    for (slot, chunk) in floats.iter_mut().zip(bytes[2..66].as_chunks::<4>().0) {
        *slot = f32::from_le_bytes(*chunk);
    }
    Ok(MotionCalPacket::from_floats(&floats))
}

/// One parsed echo line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EchoLine {
    /// `Cal1:` accelerometer offsets (3), gyroscope offsets (3), hard iron (3), field strength.
    Cal1([f32; 10]),
    /// `Cal2:` soft iron, 9 values row by row.
    Cal2([f32; 9]),
}

fn parse_values<const N: usize>(prefix: &'static str, rest: &str) -> Result<[f32; N], PacketError> {
    let fields: Vec<&str> = rest.trim().split(',').map(str::trim).collect();
    if fields.len() != N {
        return Err(PacketError::BadEcho {
            prefix,
            reason: format!("expected {N} comma-separated numbers, got {}", fields.len()),
        });
    }
    let mut out = [0.0_f32; N];
    for (i, (slot, field)) in out.iter_mut().zip(&fields).enumerate() {
        *slot = field
            .parse::<f32>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| PacketError::BadEcho {
                prefix,
                reason: format!("value {} ({field:?}) is not a finite number", i + 1),
            })?;
    }
    Ok(out)
}

/// Parses one line of device output: `Ok(Some(..))` for a `Cal1:` / `Cal2:` echo, `Ok(None)` for
/// any other line (`Raw:`, `Uni:`, text), `Err` for an echo line whose numbers are malformed.
/// Leading/trailing whitespace and `\r` are ignored.
pub fn parse_echo_line(line: &str) -> Result<Option<EchoLine>, PacketError> {
    let line = line.trim();
    if let Some(rest) = line.strip_prefix("Cal1:") {
        parse_values::<10>("Cal1:", rest).map(|v| Some(EchoLine::Cal1(v)))
    } else if let Some(rest) = line.strip_prefix("Cal2:") {
        parse_values::<9>("Cal2:", rest).map(|v| Some(EchoLine::Cal2(v)))
    } else {
        Ok(None)
    }
}

/// The latest `Cal1:` and `Cal2:` echo seen from the device.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CalEcho {
    /// Values of the latest `Cal1:` line.
    pub cal1: Option<[f32; 10]>,
    /// Values of the latest `Cal2:` line.
    pub cal2: Option<[f32; 9]>,
}

impl CalEcho {
    /// Records a parsed echo line.
    pub fn update(&mut self, line: EchoLine) {
        match line {
            EchoLine::Cal1(v) => self.cal1 = Some(v),
            EchoLine::Cal2(v) => self.cal2 = Some(v),
        }
    }

    /// Parses a line of device output and records it if it is an echo; returns whether it was
    /// one (malformed echo lines are an error and leave the state unchanged).
    pub fn feed_line(&mut self, line: &str) -> Result<bool, PacketError> {
        match parse_echo_line(line)? {
            Some(echo) => {
                self.update(echo);
                Ok(true)
            }
            None => Ok(false),
        }
    }
}

/// `MotionCal`'s `is_float_ok`: `|echoed − sent| ≤ 0.0001 + 0.00003·|sent|` (in f32 as there).
pub fn echo_value_matches(echoed: f32, sent: f32) -> bool {
    (echoed - sent).abs() <= ECHO_TOLERANCE_ABS + sent.abs() * ECHO_TOLERANCE_REL
}

/// Whether the device's echo confirms `packet`, as `MotionCal` decides it: both a `Cal1:` and a
/// `Cal2:` line were seen and every value matches within [`echo_value_matches`].
///
/// Note: `MotionCal`'s tolerance is tighter than the 3 (`Cal1:`) and 4 (`Cal2:`) decimals the
/// usual sketches print, so values such as a 1.2345 µT offset are never confirmed by it; this
/// function reproduces that behaviour rather than hide it.
pub fn confirms(packet: &MotionCalPacket, echo: &CalEcho) -> bool {
    let (Some(cal1), Some(cal2)) = (echo.cal1, echo.cal2) else {
        return false;
    };
    let ok1 = cal1
        .iter()
        .zip(packet.cal1_values())
        .all(|(e, s)| echo_value_matches(*e, s));
    let ok2 = cal2
        .iter()
        .zip(packet.cal2_values())
        .all(|(e, s)| echo_value_matches(*e, s));
    ok1 && ok2
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The test packet: values exact in binary so its bytes are known without rounding.
    fn sample() -> MotionCalPacket {
        MotionCalPacket {
            accel_offset_m_s2: [0.0; 3],
            gyro_offset_rad_s: [0.0; 3],
            mag_hard_iron_ut: [12.5, -8.25, 25.0],
            field_strength_ut: 49.0,
            soft_iron: [
                [1.0625, 0.03125, -0.03125],
                [0.03125, 0.9375, 0.046_875],
                [-0.03125, 0.046_875, 1.015_625],
            ],
        }
    }

    #[test]
    fn crc_matches_the_published_check_value() {
        // CRC-16/MODBUS check value from the CRC catalogue (reveng): "123456789" -> 0x4B37.
        assert_eq!(crc16_modbus(b"123456789"), 0x4B37);
    }

    #[test]
    fn encoding_matches_an_independent_computation() {
        // Computed independently with Python 3 (struct.pack('<16f', …) and a bitwise CRC loop
        // written from the polynomial: crc ^= b; 8× crc = (crc >> 1) ^ 0xA001 if crc & 1 else
        // crc >> 1; init 0xFFFF), recorded 2026-12-12:
        //   crc = 0x3fb5, bytes 0–65 =
        let hex = "755400000000000000000000000000000000000000000000000000004841000004c10000c841\
                   000044420000883f0000703f0000823f0000003d000000bd0000403d";
        let want: Vec<u8> = (0..hex.len() / 2)
            .map(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).expect("hex"))
            .collect();
        let bytes = encode_motioncal_packet(&sample());
        assert_eq!(&bytes[..66], &want[..]);
        assert_eq!(u16::from_le_bytes([bytes[66], bytes[67]]), 0x3FB5);
        // The firmware's acceptance test: CRC over all 68 bytes is 0.
        assert_eq!(crc16_modbus(&bytes), 0);
    }

    #[test]
    fn round_trip_and_errors() {
        let p = sample();
        let bytes = encode_motioncal_packet(&p);
        assert_eq!(decode_motioncal_packet(&bytes), Ok(p));
        for i in 0..MOTIONCAL_PACKET_LEN {
            let mut bad = bytes;
            bad[i] ^= 0x10;
            let e = decode_motioncal_packet(&bad).expect_err("corrupted");
            if i < 2 {
                assert!(matches!(e, PacketError::BadHeader { .. }), "{e}");
            } else {
                assert!(matches!(e, PacketError::BadCrc { .. }), "byte {i}: {e}");
            }
        }
        for len in 0..200 {
            let v = vec![0x75_u8; len];
            let r = decode_motioncal_packet(&v);
            if len != MOTIONCAL_PACKET_LEN {
                assert_eq!(
                    r,
                    Err(PacketError::WrongLength {
                        expected: 68,
                        got: len
                    })
                );
            }
        }
    }

    #[test]
    fn echo_lines_confirm_the_packet_within_motioncal_tolerance() {
        let p = sample();
        let mut echo = CalEcho::default();
        assert!(!confirms(&p, &echo));
        assert!(
            echo.feed_line(
                "Cal1:0.000,0.000,0.000,0.000,0.000,0.000,12.500,-8.250,25.000,49.000\r"
            )
            .expect("valid")
        );
        assert!(!confirms(&p, &echo), "Cal2 still missing");
        assert!(
            echo.feed_line("Cal2:1.0625,0.0313,-0.0313,0.0313,0.9375,0.0469,-0.0313,0.0469,1.0156")
                .expect("valid")
        );
        // 0.0313 vs 0.03125: off by 5e-5 ≤ 1e-4 + 0.03125·3e-5: confirmed.
        assert!(confirms(&p, &echo));
        assert!(
            !echo
                .feed_line("Raw:1,2,3,4,5,6,7,8,9")
                .expect("not an echo")
        );
        // A changed value is not confirmed.
        echo.feed_line("Cal1:0,0,0,0,0,0,12.6,-8.25,25,49")
            .expect("valid");
        assert!(!confirms(&p, &echo));
        for bad in [
            "Cal1:1,2,3",
            "Cal2:1,2,3,4,5,6,7,8,x",
            "Cal1:nan,0,0,0,0,0,0,0,0,0",
        ] {
            assert!(parse_echo_line(bad).is_err(), "{bad}");
        }
    }
}
