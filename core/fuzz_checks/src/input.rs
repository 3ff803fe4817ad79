//! Decoding the fuzzer's bytes into numbers and choices. Reads never fail: past the end every
//! read gives 0, so any byte string is a valid input.

/// The fuzzer's bytes, read front to back.
#[derive(Clone, Debug)]
pub struct Input<'a> {
    data: &'a [u8],
}

/// Special values that numeric code gets wrong most often.
pub const SPECIAL_F64: [f64; 12] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e30,
    -1e30,
    0.0,
    -0.0,
    5e-324,
    f64::MAX,
    f64::MIN_POSITIVE,
    1e-12,
    1e15,
];

impl<'a> Input<'a> {
    /// The input, cut to [`crate::MAX_INPUT_BYTES`].
    pub fn new(data: &'a [u8]) -> Self {
        Self {
            data: data.get(..crate::MAX_INPUT_BYTES).unwrap_or(data),
        }
    }

    /// Whether every byte has been read.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Bytes left.
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// The next byte (0 past the end).
    pub fn byte(&mut self) -> u8 {
        match self.data.split_first() {
            Some((&b, rest)) => {
                self.data = rest;
                b
            }
            None => 0,
        }
    }

    /// The next `n` bytes (fewer at the end).
    pub fn take(&mut self, n: usize) -> &'a [u8] {
        let (head, rest) = self.data.split_at(n.min(self.data.len()));
        self.data = rest;
        head
    }

    /// Everything not read yet.
    pub fn rest(&mut self) -> &'a [u8] {
        self.take(self.data.len())
    }

    /// A little-endian u16.
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.byte(), self.byte()])
    }

    /// A little-endian u64.
    pub fn u64(&mut self) -> u64 {
        let mut b = [0_u8; 8];
        for x in &mut b {
            *x = self.byte();
        }
        u64::from_le_bytes(b)
    }

    /// One of `n` choices (`n ≥ 1`).
    pub fn choice(&mut self, n: usize) -> usize {
        usize::from(self.byte()) % n.max(1)
    }

    /// A number: one tag byte, then a special value ([`SPECIAL_F64`]), any bit pattern, or a
    /// small value (`i16 / 256`, ±128) — mostly the latter, which ordinary data looks like.
    pub fn f64(&mut self) -> f64 {
        let tag = self.byte() % 32;
        match tag {
            0..12 => SPECIAL_F64[usize::from(tag)],
            12 => f64::from_bits(self.u64()),
            13 => f64::from(self.u16() as i16) * 1e3,
            _ => f64::from(self.u16() as i16) / 256.0,
        }
    }

    /// Three numbers.
    pub fn vec3(&mut self) -> nalgebra::Vector3<f64> {
        nalgebra::Vector3::new(self.f64(), self.f64(), self.f64())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_past_the_end_are_zero() {
        let mut i = Input::new(&[7]);
        assert_eq!(i.byte(), 7);
        assert_eq!(i.byte(), 0);
        assert_eq!(i.take(5), &[] as &[u8]);
        assert!(i.is_empty());
        assert!(i.f64().is_nan()); // tag 0
    }
}
