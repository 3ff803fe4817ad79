//! Rectangles of framebuffer pixels, as the GL calls take them (no GL here).

/// A rectangle in framebuffer pixels, origin bottom-left (as `glScissor` wants).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct PixelRect {
    pub left: i32,
    pub bottom: i32,
    pub width: i32,
    pub height: i32,
}

impl PixelRect {
    /// A viewport or clip rectangle of a paint callback.
    pub(crate) fn from_egui(v: &egui::epaint::ViewportInPixels) -> Self {
        Self {
            left: v.left_px,
            bottom: v.from_bottom_px,
            width: v.width_px,
            height: v.height_px,
        }
    }

    /// The parts of `self` outside `inner` (which lies within it): the bands below and above
    /// `inner` across the whole width, and those left and right of it between them; empty
    /// bands left out.
    pub(crate) fn around(self, inner: Self) -> impl Iterator<Item = Self> {
        let (right, top) = (self.left + self.width, self.bottom + self.height);
        let (inner_right, inner_top) = (inner.left + inner.width, inner.bottom + inner.height);
        [
            (self.left, self.bottom, right, inner.bottom),
            (self.left, inner_top, right, top),
            (self.left, inner.bottom, inner.left, inner_top),
            (inner_right, inner.bottom, right, inner_top),
        ]
        .into_iter()
        .filter(|(l, b, r, t)| r > l && t > b)
        .map(|(left, bottom, r, t)| Self {
            left,
            bottom,
            width: r - left,
            height: t - bottom,
        })
    }

    /// The overlap of two rectangles (`None` if empty).
    pub(crate) fn intersect(self, other: Self) -> Option<Self> {
        let left = self.left.max(other.left);
        let bottom = self.bottom.max(other.bottom);
        let right = (self.left + self.width).min(other.left + other.width);
        let top = (self.bottom + self.height).min(other.bottom + other.height);
        (right > left && top > bottom).then_some(Self {
            left,
            bottom,
            width: right - left,
            height: top - bottom,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bands_around_an_inner_rectangle_tile_the_rest_of_the_outer_one() {
        let outer = PixelRect {
            left: 10,
            bottom: 20,
            width: 300,
            height: 200,
        };
        let area = |r: PixelRect| i64::from(r.width) * i64::from(r.height);
        for inner in [
            PixelRect {
                left: 40,
                bottom: 50,
                width: 100,
                height: 60,
            },
            outer,
            PixelRect {
                left: 10,
                bottom: 20,
                width: 300,
                height: 5,
            },
        ] {
            let bands: Vec<PixelRect> = outer.around(inner).collect();
            let mut all = bands.clone();
            all.push(inner);
            // Pairwise apart, all inside the outer rectangle, areas adding up to its area.
            for (k, a) in all.iter().enumerate() {
                assert_eq!(a.intersect(outer), Some(*a), "{a:?} inside");
                for b in &all[k + 1..] {
                    assert_eq!(a.intersect(*b), None, "{a:?} and {b:?} apart");
                }
            }
            assert_eq!(
                all.iter().map(|r| area(*r)).sum::<i64>(),
                area(outer),
                "{bands:?}"
            );
        }
    }

    #[test]
    fn pixel_rect_intersection() {
        let a = PixelRect {
            left: 0,
            bottom: 0,
            width: 100,
            height: 50,
        };
        let b = PixelRect {
            left: 50,
            bottom: 20,
            width: 100,
            height: 100,
        };
        assert_eq!(
            a.intersect(b),
            Some(PixelRect {
                left: 50,
                bottom: 20,
                width: 50,
                height: 30
            })
        );
        let far = PixelRect { left: 200, ..b };
        assert_eq!(a.intersect(far), None);
    }
}
