//! `MotionCal`'s 68-byte calibration packet and the `Cal1:`/`Cal2:` echo.

use imulab_core::calibration::packet::{
    CalEcho, EchoLine, MOTIONCAL_PACKET_LEN, MotionCalPacket, PacketError, confirms, crc16_modbus,
    decode_motioncal_packet, encode_motioncal_packet, parse_echo_line,
};

use crate::Input;

fn packet_from_floats(f: &[f32; 16]) -> MotionCalPacket {
    MotionCalPacket {
        accel_offset_m_s2: [f[0], f[1], f[2]],
        gyro_offset_rad_s: [f[3], f[4], f[5]],
        mag_hard_iron_ut: [f[6], f[7], f[8]],
        field_strength_ut: f[9],
        soft_iron: [
            [f[10], f[13], f[14]],
            [f[13], f[11], f[15]],
            [f[14], f[15], f[12]],
        ],
    }
}

fn bits(p: &MotionCalPacket) -> Vec<u32> {
    p.cal1_values()
        .iter()
        .chain(p.cal2_values().iter())
        .map(|v| v.to_bits())
        .collect()
}

/// `packet`: four promises, all on the same bytes.
/// 1. Decoding any bytes gives a packet or an error, never a panic; the error matches the
///    defect (length, header, CRC), and a decoded packet re-encodes to the same 68 bytes.
/// 2. Any 16 floats (NaN payloads included) encode to a packet with a zero CRC residue that
///    decodes to the same bits; corrupting any one byte is caught.
/// 3. Any text is an echo line, another line, or an error; echoed values are finite.
/// 4. A packet of finite values, echoed as firmware prints it (`{}` of f32, exact), is
///    confirmed by [`confirms`].
pub fn packet(data: &[u8]) {
    let mut input = Input::new(data);
    let whole = input.rest();

    // 1. Decode.
    match decode_motioncal_packet(whole) {
        Ok(p) => {
            assert_eq!(
                encode_motioncal_packet(&p)[..],
                whole[..],
                "decode → encode changed the bytes"
            );
        }
        Err(PacketError::WrongLength { got, expected }) => {
            assert!(got == whole.len() && expected == MOTIONCAL_PACKET_LEN && got != expected);
        }
        Err(PacketError::BadHeader { got }) => assert_eq!(got[..], whole[..2]),
        Err(PacketError::BadCrc { stored, computed }) => {
            assert_ne!(stored, computed);
            assert_ne!(crc16_modbus(whole), 0, "CRC residue 0 but BadCrc");
        }
        Err(e @ PacketError::BadEcho { .. }) => panic!("decode gave an echo error: {e}"),
    }
    // The first 68 bytes as a packet, with the header forced (reaches the CRC check).
    let mut first = [0_u8; MOTIONCAL_PACKET_LEN];
    for (slot, b) in first.iter_mut().zip(whole) {
        *slot = *b;
    }
    first[..2].copy_from_slice(&[117, 84]);
    if let Ok(p) = decode_motioncal_packet(&first) {
        assert_eq!(encode_motioncal_packet(&p), first);
    }

    // 2. Encode any floats.
    let mut floats = [0.0_f32; 16];
    let mut floats_input = Input::new(whole);
    for f in &mut floats {
        let b = [
            floats_input.byte(),
            floats_input.byte(),
            floats_input.byte(),
            floats_input.byte(),
        ];
        *f = f32::from_le_bytes(b);
    }
    let p = packet_from_floats(&floats);
    let bytes = encode_motioncal_packet(&p);
    assert_eq!(crc16_modbus(&bytes), 0, "encoded packet's CRC residue");
    let back = decode_motioncal_packet(&bytes).unwrap_or_else(|e| panic!("own packet: {e}"));
    assert_eq!(bits(&back), bits(&p), "encode → decode changed the floats");
    let i = whole.first().map_or(0, |&b| usize::from(b)) % MOTIONCAL_PACKET_LEN;
    let mut bad = bytes;
    bad[i] ^= whole.get(1).copied().unwrap_or(1).max(1);
    assert!(
        decode_motioncal_packet(&bad).is_err(),
        "byte {i} corrupted, still decoded"
    );

    // 3. Echo lines from any text.
    let text = String::from_utf8_lossy(whole);
    let mut echo = CalEcho::default();
    for line in text.split('\n') {
        match parse_echo_line(line) {
            Ok(Some(EchoLine::Cal1(v))) => assert!(v.iter().all(|x| x.is_finite()), "{v:?}"),
            Ok(Some(EchoLine::Cal2(v))) => assert!(v.iter().all(|x| x.is_finite()), "{v:?}"),
            Ok(None) | Err(_) => {}
        }
        let _ = echo.feed_line(line);
    }
    let _ = confirms(&p, &echo);

    // 4. A finite packet echoed exactly is confirmed.
    if floats.iter().all(|f| f.is_finite()) {
        let join = |v: &[f32]| {
            v.iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(",")
        };
        let mut echo = CalEcho::default();
        let cal1 = format!("Cal1:{}\r", join(&p.cal1_values()));
        let cal2 = format!("Cal2:{}", join(&p.cal2_values()));
        assert_eq!(echo.feed_line(&cal1), Ok(true), "{cal1}");
        assert_eq!(echo.feed_line(&cal2), Ok(true), "{cal2}");
        assert!(
            confirms(&p, &echo),
            "exact echo not confirmed: {cal1} {cal2}"
        );
    }
}
