//! The basic operations of Table 26 in NXP's Sensor Fusion Library user guide, section 10.2
//! (quaternions), written once over a generic scalar so that their floating-point operation
//! counts can be *counted* (with [`Counted`]) rather than quoted.
//!
//! Counts of these implementations (multiplications + additions/subtractions; negations are
//! free sign flips and not counted), checked in the tests:
//!
//! | operation | here | Table 26 |
//! |---|---|---|
//! | quaternion product (2 rotations) | 16 mul + 12 add = 28 | 28 |
//! | matrix product (2 rotations) | 27 mul + 18 add = 45 | 45 |
//! | matrix × vector | 9 mul + 6 add = 15 | 15 |
//! | `q·V·q*`, two full Hamilton products | 32 mul + 24 add = 56 | 52 |
//! | `q·V·q*`, using `V₀ = 0` and `W₀ = 0` | 24 mul + 17 add = 41 | — |
//!
//! The user guide's 52 is not reproduced by either way of counting: it equals the full 56 less
//! the 4 multiplications by `V₀ = 0` (with their additions still counted).

use std::ops::{Add, Mul, Neg, Sub};

/// The arithmetic the operations need. Implemented for `f64` and [`Counted`].
pub trait Scalar:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    /// Zero of the same kind as `self` (not an arithmetic operation).
    #[must_use]
    fn zero_like(&self) -> Self;
}

impl Scalar for f64 {
    fn zero_like(&self) -> Self {
        0.0
    }
}

/// Hamilton product of scalar-first quaternions (section 10.2, Eqn. 11).
pub fn hamilton_product<T: Scalar>(p: [T; 4], q: [T; 4]) -> [T; 4] {
    let [p0, p1, p2, p3] = p;
    let [q0, q1, q2, q3] = q;
    [
        p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3,
        p0 * q1 + p1 * q0 + p2 * q3 - p3 * q2,
        p0 * q2 - p1 * q3 + p2 * q0 + p3 * q1,
        p0 * q3 + p1 * q2 - p2 * q1 + p3 * q0,
    ]
}

/// `W = q·V·q*` with two full Hamilton products (`V = (0, v)`); returns the vector part.
pub fn rotate_vector_qvq<T: Scalar>(q: [T; 4], v: [T; 3]) -> [T; 3] {
    let zero = v[0].zero_like();
    let qv = hamilton_product(q, [zero, v[0], v[1], v[2]]);
    let w = hamilton_product(qv, [q[0], -q[1], -q[2], -q[3]]);
    [w[1], w[2], w[3]]
}

/// `W = q·V·q*` using that `V` and `W` have zero scalar part (the terms with `V₀` and the
/// scalar part of the result are not computed).
pub fn rotate_vector_qvq_pure<T: Scalar>(q: [T; 4], v: [T; 3]) -> [T; 3] {
    let [q0, q1, q2, q3] = q;
    let [v1, v2, v3] = v;
    // t = q·(0, v)
    let t0 = -(q1 * v1) - q2 * v2 - q3 * v3;
    let t1 = q0 * v1 + q2 * v3 - q3 * v2;
    let t2 = q0 * v2 - q1 * v3 + q3 * v1;
    let t3 = q0 * v3 + q1 * v2 - q2 * v1;
    // vector part of t·q*, q* = (q0, −q1, −q2, −q3)
    [
        -(t0 * q1) + t1 * q0 - t2 * q3 + t3 * q2,
        -(t0 * q2) + t1 * q3 + t2 * q0 - t3 * q1,
        -(t0 * q3) - t1 * q2 + t2 * q1 + t3 * q0,
    ]
}

/// Product of two 3×3 matrices, row-major.
pub fn matrix_product<T: Scalar>(a: &[[T; 3]; 3], b: &[[T; 3]; 3]) -> [[T; 3]; 3] {
    std::array::from_fn(|r| {
        std::array::from_fn(|c| a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c])
    })
}

/// Matrix (row-major) times vector.
pub fn matrix_vector<T: Scalar>(m: &[[T; 3]; 3], v: [T; 3]) -> [T; 3] {
    std::array::from_fn(|r| m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2])
}

/// An `f64` that counts the multiplications and additions done with it (in a shared counter):
/// evaluate an operation on `Counted` values, then read [`OpCount`].
#[derive(Clone, Copy, Debug)]
pub struct Counted<'a> {
    /// The value.
    pub value: f64,
    counter: &'a std::cell::Cell<OpCount>,
}

/// Counted operations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCount {
    /// Multiplications.
    pub mul: usize,
    /// Additions and subtractions.
    pub add: usize,
}

impl OpCount {
    /// `mul + add`.
    pub fn total(&self) -> usize {
        self.mul + self.add
    }
}

impl<'a> Counted<'a> {
    /// A counted value that reports to `counter`.
    pub fn new(value: f64, counter: &'a std::cell::Cell<OpCount>) -> Self {
        Self { value, counter }
    }

    fn bump(&self, mul: usize, add: usize) {
        let mut c = self.counter.get();
        c.mul += mul;
        c.add += add;
        self.counter.set(c);
    }
}

impl Add for Counted<'_> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        self.bump(0, 1);
        Self {
            value: self.value + o.value,
            ..self
        }
    }
}

impl Sub for Counted<'_> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        self.bump(0, 1);
        Self {
            value: self.value - o.value,
            ..self
        }
    }
}

impl Mul for Counted<'_> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        self.bump(1, 0);
        Self {
            value: self.value * o.value,
            ..self
        }
    }
}

impl Neg for Counted<'_> {
    type Output = Self;
    fn neg(self) -> Self {
        Self {
            value: -self.value,
            ..self
        }
    }
}

impl Scalar for Counted<'_> {
    fn zero_like(&self) -> Self {
        Self {
            value: 0.0,
            ..*self
        }
    }
}

/// The operation counts of the Table 26 operations, counted by running them on [`Counted`]
/// values: `(quaternion product, matrix product, matrix × vector, qVq* full, qVq* pure)`.
pub fn table26_counts() -> [OpCount; 5] {
    let cell = std::cell::Cell::new(OpCount::default());
    let c = |x: f64| Counted::new(x, &cell);
    let measure = |f: &dyn Fn()| {
        cell.set(OpCount::default());
        f();
        cell.get()
    };
    let q = [c(0.5), c(0.5), c(0.5), c(0.5)];
    let v = [c(1.0), c(2.0), c(3.0)];
    let m = [
        [c(1.0), c(0.0), c(0.0)],
        [c(0.0), c(1.0), c(0.0)],
        [c(0.0), c(0.0), c(1.0)],
    ];
    [
        measure(&|| {
            let _ = hamilton_product(q, q);
        }),
        measure(&|| {
            let _ = matrix_product(&m, &m);
        }),
        measure(&|| {
            let _ = matrix_vector(&m, v);
        }),
        measure(&|| {
            let _ = rotate_vector_qvq(q, v);
        }),
        measure(&|| {
            let _ = rotate_vector_qvq_pure(q, v);
        }),
    ]
}
