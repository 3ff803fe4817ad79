#!/usr/bin/env python3
"""Writes the hand-made seed inputs of each fuzz target into core/fuzz/corpus/<target>/seed_*.

The seeds start the fuzzer inside each format and fit (libFuzzer then mutates them; run.sh
minimises the corpus, keeping these only where they add coverage). The byte layouts are those
the checks decode (core/fuzz_checks/src/*.rs). Generated text only: no shared/data contents.
"""
import gzip, math, os, struct, sys

root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
corpus = os.path.join(root, "core", "fuzz", "corpus")


def put(target, name, data):
    d = os.path.join(corpus, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "seed_" + name), "wb") as f:
        f.write(data)


def stream_input(flags, sizes, body):
    # flags, n_sizes byte (8 → all eight), 8 chunk sizes, line cap, warning cap, u16 position.
    return bytes([flags, 7]) + bytes(sizes) + bytes([0, 0, 0, 0x80]) + body


with gzip.open(os.path.join(root, "assets", "demo.csv.gz"), "rb") as f:
    demo = b"".join(f.readline() for _ in range(5))

bodies = {
    "xio": demo,
    "xio_crlf": demo.replace(b"\n", b"\r\n"),
    "generic_semicolon": b"t;ax;ay;az;gx;gy;gz\n0,00;0,1;0,2;9,8;0,01;0,02;0,03\n0,01;0,1;0,2;9,8;0,01;0,02;0,03\n",
    "generic_tab_units": b"time_us\tgyro_x [rad/s]\tgyro_y [rad/s]\tgyro_z [rad/s]\n0\t0.1\t0\t0\n10000\t0.1\t0\t0\n20000\tnan\t0\t0\n",
    "xyz": b"12.5,-3,40\n13,-2.5,41\n-30,10,5\n",
    "motioncal": b"Hello\nRaw:100,-200,8192,1,2,3,300,-150,420\nUni:0.12,-0.24,9.81,0.002,0.004,0.006,30.0,-15.0,42.0\n"
                 b"Raw:101,-201,8190,1,2,3,301,-151,421\nCal1:0,0,0,0,0,0,1,2,3,50\n",
    "ximu3": b"I,1000,0.1,0.2,0.3,0.0,0.0,1.0\nM,1500,0.4,0.1,0.9\nI,3500,0.1,0.2,0.3,0.0,0.0,1.0\n"
             b"Q,3600,1,0,0,0\nR,3700,1,0,0,0,1,0,0,0,1\nA,3800,10,20,30\nN,3900,Hello\n",
    "adafruit": b"Orientation: 10.00, 20.00, 30.00\nQuaternion: 0.9, 0.1, 0.2, 0.3\nOrientation: 11, 21, 31\n",
    "header_only": b"Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s)\n",
    "bom_utf16": b"\xff\xfeT\x00i\x00m\x00e\x00\n\x00",
    "long_line": b"x" * 200 + b"\n1,2,3\n",
}
sizes_list = [[1] * 8, [7, 0, 3, 64, 1, 200, 2, 5], [255] * 8]
for i, (name, body) in enumerate(bodies.items()):
    put("stream_chunks", name, stream_input(0, sizes_list[i % 3], body))
put("stream_chunks", "xio_gzip_live", stream_input(1 | 4, [3, 17, 1, 0, 9, 33, 2, 5], demo))
put("stream_chunks", "motioncal_gzip_cut", stream_input(1 | 2, [5] * 8, bodies["motioncal"]))
# UTF-16 with a byte-order mark is transcoded (LE and BE; code units and surrogate pairs split
# by odd chunk sizes; an unpaired surrogate, a dangling odd byte; gzipped and taken live).
utf16_text = demo.decode() .replace("\n", "\r\n", 2) + "# \u00b5T \U0001f9ed\n"
utf16_le = b"\xff\xfe" + utf16_text.encode("utf-16-le")
utf16_be = b"\xfe\xff" + utf16_text.encode("utf-16-be")
lone = b"\xff\xfe" + "Time (s),x\n".encode("utf-16-le") + b"\x00\xd8" + "1,2\n".encode("utf-16-le") + b"\x00\xdc3"
put("stream_chunks", "utf16_le_xio", stream_input(0, [1, 3, 2, 5, 7, 1, 0, 9], utf16_le))
put("stream_chunks", "utf16_be_xio_live", stream_input(4, [3, 1, 2, 8, 0, 5, 1, 33], utf16_be))
put("stream_chunks", "utf16_le_gzip", stream_input(1 | 4, [2, 9, 1, 4, 0, 17, 3, 6], utf16_le))
put("stream_chunks", "utf16_unpaired", stream_input(16, [1, 2, 3, 1, 1, 2, 5, 1], lone))
put("stream_chunks", "long_line_small_cap", stream_input(8 | 16 | 4, [13, 1, 50, 2, 0, 7, 90, 3], bodies["long_line"] * 2))

# line_protocol: bytes the line builder decodes (head index, head byte, field count, fields…).
put("line_protocol", "raw", bytes([0, 0, 9] + [4, 14, 0, 40] * 9 + [0]))
put("line_protocol", "ximu3_i", bytes([4, 1, 0, 0, 0, 0, 0, 0, 0, 100, 6] + [4, 14, 0, 40] * 6 + [0]))
put("line_protocol", "quaternion", bytes([3, 2, 4] + [4, 14, 0, 1] * 4 + [2]))
put("line_protocol", "cal1", bytes([18, 0, 10] + [2, 5, 0] * 10 + [1]))

# packet: a valid packet (MotionCal's layout), then an echo; and plain text.
def crc16(data):
    crc = 0xFFFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ 0xA001 if crc & 1 else crc >> 1
    return crc

body = bytes([117, 84]) + struct.pack("<16f", 0, 0, 0, 0, 0, 0, 12.5, -8.25, 25, 49,
                                      1.0625, 0.9375, 1.015625, 0.03125, -0.03125, 0.046875)
packet = body + struct.pack("<H", crc16(body))
put("packet", "valid", packet)
put("packet", "echo", b"Cal1:0,0,0,0,0,0,12.5,-8.25,25,49\nCal2:1,0,0,0,1,0,0,0,1\n")

# convert_input: first byte picks the option (0 quat, 1 matrix, 2 euler, 3 axis-angle, 4 rotvec).
for name, head, text in [
    ("quat", 0, b"1,0,0,0"), ("matrix", 1, b"0,-1,0,1,0,0,0,0,1"), ("euler", 2, b"ZYX:30,10,5"),
    ("euler_extrinsic", 2 | 0x20, b"XYX:10,90,20"), ("axis_angle", 3, b"0,0,2,90"),
    ("rotvec", 4, b"0.1,0.2,0.3"), ("structured", 0x80 | 0x40 | 2, bytes([2, 1, 30, 1, 14, 0, 40, 1, 15, 1, 1])),
]:
    put("convert_input", name, bytes([head]) + text)

# calib_fits: count byte, count mode, shape, centre (3 numbers), scale (3), spice, ….
def num(v):  # tag ≥ 14: i16/256
    return bytes([20]) + struct.pack("<h", int(v * 256))
for name, count, mode, shape, spice in [
    ("sphere_200", 50, 3, 0, 0), ("half_sphere_100", 60, 2, 1, 0), ("plane", 100, 2, 2, 0),
    ("line", 100, 2, 3, 0), ("cluster", 3, 0, 4, 0), ("sphere_spiced", 50, 3, 0, 40),
]:
    head = bytes([count, mode, shape]) + num(10) + num(-20) + num(5) + num(2) + num(-3) + num(1) + bytes([spice])
    put("calib_fits", name, head + bytes([100, 17]) * 120)

# filters: steps; tag ≥ 3 is a sample, its spoil byte ≥ 2 (mod 8) keeps dt 0.01.
put("filters", "still", bytes([3, 2]) * 200)
put("filters", "spoilt", (bytes([3, 2]) * 20 + bytes([3, 8 | 4, 20, 0, 1, 20, 0, 2, 20, 0, 3])) * 10
    + bytes([0, 1, 20, 0, 64, 1, 1, 2]) + bytes([3, 2]) * 20)
print("seeds written under", os.path.normpath(corpus))
