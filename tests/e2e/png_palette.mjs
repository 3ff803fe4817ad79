// A screenshot PNG made small for the docs: its colours reduced to a palette of at most 256
// (the app's flat panels and text need few; the 3D views' shading takes the rest) and written
// as an indexed PNG. Node's zlib only, so the docs' pictures need no image library (the
// decoder is png.mjs's).

import zlib from 'node:zlib';
import { decodePng } from './png.mjs';

const SIGNATURE = Buffer.from([137, 80, 78, 71, 13, 10, 26, 10]);

const CRC_TABLE = Array.from({ length: 256 }, (_, n) => {
  let c = n;
  for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  return c >>> 0;
});

function crc32(buf) {
  let c = 0xffffffff;
  for (const b of buf) c = CRC_TABLE[(c ^ b) & 255] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

function chunk(type, data) {
  const head = Buffer.alloc(8);
  head.writeUInt32BE(data.length, 0);
  head.write(type, 4, 'latin1');
  const crc = Buffer.alloc(4);
  crc.writeUInt32BE(crc32(Buffer.concat([head.subarray(4), data])), 0);
  return Buffer.concat([head, data, crc]);
}

/**
 * `png` (8-bit RGB or RGBA, as Chromium's screenshots are) as an indexed PNG of at most 256 colours: the pixels binned at 5 bits
 * a channel, the most common bins (each at least a little apart from those taken before) the
 * palette, each at the mean colour of its pixels, and every pixel the palette colour nearest to
 * its bin.
 */
export function paletted(png) {
  const { width, height, channels, data: rgb } = decodePng(png);
  if (channels < 3) throw new Error('not an RGB PNG');
  const n = width * height;
  const bins = 1 << 15;
  const count = new Uint32Array(bins);
  const sum = new Float64Array(bins * 3);
  const binOf = new Uint16Array(n);
  for (let i = 0; i < n; i++) {
    const r = rgb[i * channels];
    const g = rgb[i * channels + 1];
    const b = rgb[i * channels + 2];
    const bin = ((r >> 3) << 10) | ((g >> 3) << 5) | (b >> 3);
    binOf[i] = bin;
    count[bin]++;
    sum[bin * 3] += r;
    sum[bin * 3 + 1] += g;
    sum[bin * 3 + 2] += b;
  }
  const used = [];
  for (let bin = 0; bin < bins; bin++) if (count[bin]) used.push(bin);
  used.sort((a, b) => count[b] - count[a]);
  const mean = (bin) => [0, 1, 2].map((k) => sum[bin * 3 + k] / count[bin]);
  const dist = (p, q) => (p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 + (p[2] - q[2]) ** 2;
  const palette = [];
  // First the common colours that differ from those taken (text on a panel needs its ramp),
  // then, while there is room, the most common of the rest.
  for (const minDist of [12 * 12, 0]) {
    for (const bin of used) {
      if (palette.length === 256) break;
      const c = mean(bin);
      if (!palette.some((p) => dist(p, c) <= minDist)) palette.push(c);
    }
  }
  const nearest = new Int16Array(bins).fill(-1);
  const index = Buffer.alloc((width + 1) * height);
  for (let y = 0; y < height; y++) {
    index[y * (width + 1)] = 0; // filter: none (the best for a paletted image)
    for (let x = 0; x < width; x++) {
      const bin = binOf[y * width + x];
      if (nearest[bin] < 0) {
        const c = mean(bin);
        let best = 0;
        for (let k = 1; k < palette.length; k++) if (dist(palette[k], c) < dist(palette[best], c)) best = k;
        nearest[bin] = best;
      }
      index[y * (width + 1) + 1 + x] = nearest[bin];
    }
  }
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(width, 0);
  ihdr.writeUInt32BE(height, 4);
  ihdr.set([8, 3, 0, 0, 0], 8);
  const plte = Buffer.from(palette.flatMap((c) => c.map((v) => Math.round(v))));
  return Buffer.concat([
    SIGNATURE,
    chunk('IHDR', ihdr),
    chunk('PLTE', plte),
    chunk('IDAT', zlib.deflateSync(index, { level: 9 })),
    chunk('IEND', Buffer.alloc(0)),
  ]);
}
