//! Where the reference sphere (and a fitted ellipsoid drawn with it) lies on screen: the convex
//! outline that the view's labels keep clear of, and the places just outside it where a label
//! goes, so that no label covers the sphere the points are read against.

use glam::{Mat3, Mat4, Vec3};

use crate::render::to_screen;

/// Points sampled on each silhouette. The polygon through them lies inside the true outline
/// by up to `1 - cos(π/48)` (0.2 %) of its radius, half a point in a large view; the outline
/// is the polygon round it instead ([`around_silhouette`]), which holds the true outline whole,
/// so that the gap kept round a label is kept from the sphere itself.
const SILHOUETTE_POINTS: usize = 48;

/// The convex outline on screen (egui points) of one or more ellipsoids.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Outline {
    /// The convex hull's corners, counter-clockwise on screen (y down).
    corners: Vec<egui::Pos2>,
    bounds: egui::Rect,
}

impl Outline {
    /// The outline of the ellipsoids `{centre + axes · u : |u| = 1}` seen from `eye` through
    /// `clip_from_world` into `scene`. `None` when there is none to keep clear of: no (finite,
    /// non-degenerate) ellipsoid, the eye inside one of them, or one reaching behind the eye
    /// (then its outline on screen is unbounded).
    pub(super) fn of_ellipsoids(
        ellipsoids: &[(Vec3, Mat3)],
        eye: Vec3,
        clip_from_world: &Mat4,
        scene: egui::Rect,
    ) -> Option<Self> {
        let mut points = Vec::with_capacity(ellipsoids.len() * SILHOUETTE_POINTS);
        for (centre, axes) in ellipsoids {
            for p in around_silhouette(*centre, *axes, eye)? {
                points.push(to_screen(clip_from_world, p, scene)?);
            }
        }
        let corners = convex_hull(points);
        if corners.len() < 3 {
            return None;
        }
        let bounds = egui::Rect::from_points(&corners);
        Some(Self { corners, bounds })
    }

    /// The smallest rectangle holding the outline.
    pub(super) fn bounds(&self) -> egui::Rect {
        self.bounds
    }

    /// Whether `rect` lies wholly outside the outline (touching counts as outside).
    #[cfg(test)]
    fn clear_of(&self, rect: egui::Rect) -> bool {
        if !rect.intersects(self.bounds) {
            return true;
        }
        // Two convex shapes are apart when some edge of one has the other wholly on its outer
        // side; the rectangle's own edges are the bounding-box test above.
        let corners = [
            rect.left_top(),
            rect.right_top(),
            rect.right_bottom(),
            rect.left_bottom(),
        ];
        self.edges()
            .any(|(a, outward)| corners.iter().all(|c| outward.dot(*c - a) >= 0.0))
    }

    /// Each edge's first corner and its outward normal (not of unit length).
    fn edges(&self) -> impl Iterator<Item = (egui::Pos2, egui::Vec2)> + '_ {
        let n = self.corners.len();
        (0..n).map(move |i| {
            let a = self.corners[i];
            let b = self.corners[(i + 1) % n];
            // The outward normal of an edge of a hull whose turns have a negative cross
            // product (counter-clockwise as seen on a y-down screen).
            (a, egui::vec2(a.y - b.y, b.x - a.x))
        })
    }

    /// Where a rectangle of `size` goes when moved from the outline's centre along `direction`
    /// until it is `gap` clear of the outline: its centre, at the nearest such place along that
    /// ray. The centres where the padded rectangle overlaps the outline make a convex polygon
    /// (the outline grown by the rectangle: its edges are the outline's and the rectangle's),
    /// so the ray leaves it at the nearest of the lines of those edges that it crosses outward.
    pub(super) fn outside(&self, direction: egui::Vec2, size: egui::Vec2, gap: f32) -> egui::Pos2 {
        let dir = direction.normalized();
        let dir = if dir.is_finite() && dir.length() > 0.5 {
            dir
        } else {
            egui::vec2(0.0, -1.0)
        };
        let from = self.bounds.center();
        let half = 0.5 * size + egui::Vec2::splat(gap);
        let b = self.bounds;
        // Each edge line of the grown polygon as (normal n, point a on the outline's edge):
        // the centres c with n·(c − a) > |n.x|·half.x + |n.y|·half.y are clear of that edge.
        let sides = [
            (b.left_top(), egui::vec2(-1.0, 0.0)),
            (b.right_top(), egui::vec2(1.0, 0.0)),
            (b.left_top(), egui::vec2(0.0, -1.0)),
            (b.left_bottom(), egui::vec2(0.0, 1.0)),
        ];
        let mut t = f32::INFINITY;
        for (a, n) in self.edges().chain(sides) {
            let slack = n.x.abs() * half.x + n.y.abs() * half.y - n.dot(from - a);
            if slack < 0.0 {
                // Clear where it starts.
                return from;
            }
            let rate = n.dot(dir);
            if rate > 1e-9 {
                t = t.min(slack / rate);
            }
        }
        if t.is_finite() { from + dir * t } else { from }
    }
}

/// The points where the lines of sight from `eye` touch the ellipsoid
/// `{centre + axes · u : |u| = 1}` (the circle that bounds it as seen from the eye, mapped from
/// the unit sphere, since a linear map keeps tangency); `None` for a degenerate or non-finite
/// ellipsoid, or the eye on or inside it.
pub(super) fn silhouette(centre: Vec3, axes: Mat3, eye: Vec3) -> Option<Vec<Vec3>> {
    tangent_circle(centre, axes, eye, 1.0)
}

/// The polygon whose sides touch the silhouette of [`silhouette`] at the middle of each side:
/// its points moved out from the circle's centre by `1 / cos(π / n)`. The polygon and the
/// circle lie in one plane in front of the eye, so the polygon seen from the eye holds the
/// ellipsoid's outline whole.
fn around_silhouette(centre: Vec3, axes: Mat3, eye: Vec3) -> Option<Vec<Vec3>> {
    let out = 1.0 / (std::f32::consts::PI / SILHOUETTE_POINTS as f32).cos();
    tangent_circle(centre, axes, eye, out)
}

/// [`silhouette`]'s circle with its radius scaled by `scale`, at `SILHOUETTE_POINTS` points.
fn tangent_circle(centre: Vec3, axes: Mat3, eye: Vec3, scale: f32) -> Option<Vec<Vec3>> {
    if !(centre.is_finite() && axes.is_finite()) || axes.determinant().abs() < 1e-12 {
        return None;
    }
    // The eye in the unit sphere's frame, at distance d > 1 from its centre: the tangent points
    // form the circle of centre e/d², radius sqrt(1 − 1/d²), in the plane normal to e.
    let e = axes.inverse() * (eye - centre);
    let d2 = e.length_squared();
    if !(d2.is_finite() && d2 > 1.0 + 1e-6) {
        return None;
    }
    let middle = e / d2;
    let radius = (1.0 - 1.0 / d2).sqrt() * scale;
    let (u, v) = (e / d2.sqrt()).any_orthonormal_pair();
    Some(
        (0..SILHOUETTE_POINTS)
            .map(|k| {
                let t = std::f32::consts::TAU * k as f32 / SILHOUETTE_POINTS as f32;
                let (s, c) = t.sin_cos();
                centre + axes * (middle + radius * (c * u + s * v))
            })
            .collect(),
    )
}

/// The convex hull of `points` (Andrew's monotone chain), counter-clockwise on a y-down screen;
/// collinear points left out.
fn convex_hull(mut points: Vec<egui::Pos2>) -> Vec<egui::Pos2> {
    points.retain(|p| p.x.is_finite() && p.y.is_finite());
    points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    // Cross product of (a − o) and (b − o): positive for a left turn in y-up axes, which on a
    // y-down screen is a clockwise turn; the chains below keep the turns of one sign.
    let cross = |o: egui::Pos2, a: egui::Pos2, b: egui::Pos2| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    let chain = |ordered: &mut dyn Iterator<Item = egui::Pos2>| {
        let mut chain: Vec<egui::Pos2> = Vec::new();
        for p in ordered {
            while let [.., o, a] = chain[..]
                && cross(o, a, p) >= 0.0
            {
                chain.pop();
            }
            chain.push(p);
        }
        // Its last point starts the other chain.
        chain.pop();
        chain
    };
    let mut hull = chain(&mut points.iter().copied());
    hull.extend(chain(&mut points.iter().rev().copied()));
    hull
}

#[cfg(test)]
mod tests {
    use super::*;

    fn turns_negative(corners: &[egui::Pos2]) -> Vec<bool> {
        let n = corners.len();
        (0..n)
            .map(|i| {
                let (o, a, b) = (corners[i], corners[(i + 1) % n], corners[(i + 2) % n]);
                (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x) < 0.0
            })
            .collect()
    }

    #[test]
    fn the_hull_of_a_square_and_inner_points_is_the_square_turning_one_way() {
        let pts = vec![
            egui::pos2(0.0, 0.0),
            egui::pos2(10.0, 0.0),
            egui::pos2(10.0, 10.0),
            egui::pos2(0.0, 10.0),
            egui::pos2(5.0, 5.0),
            egui::pos2(5.0, 0.0),
            egui::pos2(2.0, 7.0),
        ];
        let hull = convex_hull(pts);
        assert_eq!(hull.len(), 4, "{hull:?}");
        // Counter-clockwise as seen on a y-down screen: a negative cross product each turn.
        let turns = turns_negative(&hull);
        assert!(turns.iter().all(|n| *n), "{hull:?}: {turns:?}");
    }

    #[test]
    fn a_square_outline_is_clear_of_rectangles_beside_it_and_not_of_ones_over_it() {
        let outline = Outline {
            corners: convex_hull(vec![
                egui::pos2(0.0, 0.0),
                egui::pos2(10.0, 0.0),
                egui::pos2(10.0, 10.0),
                egui::pos2(0.0, 10.0),
            ]),
            bounds: egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(10.0, 10.0)),
        };
        let r = |x0, y0, x1, y1| egui::Rect::from_min_max(egui::pos2(x0, y0), egui::pos2(x1, y1));
        assert!(outline.clear_of(r(11.0, 0.0, 20.0, 5.0)));
        assert!(outline.clear_of(r(-9.0, -9.0, -1.0, -1.0)));
        assert!(!outline.clear_of(r(9.0, 9.0, 20.0, 20.0)));
        assert!(!outline.clear_of(r(2.0, 2.0, 3.0, 3.0)), "inside");
        assert!(!outline.clear_of(r(-5.0, -5.0, 15.0, 15.0)), "around");
        // Moved up from the centre, a 4×2 rectangle 1 clear of the square sits at y = -2.
        let p = outline.outside(egui::vec2(0.0, -1.0), egui::vec2(4.0, 2.0), 1.0);
        assert!(
            (p.x - 5.0).abs() < 1e-3 && (p.y + 2.0).abs() < 1e-3,
            "{p:?}"
        );
    }

    #[test]
    fn a_label_moved_outside_an_ellipse_is_clear_of_it_and_no_nearer_place_on_its_ray_is() {
        let ellipse: Vec<egui::Pos2> = (0..48)
            .map(|k| {
                let t = std::f32::consts::TAU * k as f32 / 48.0;
                egui::pos2(200.0 + 120.0 * t.cos(), 150.0 + 80.0 * t.sin())
            })
            .collect();
        let corners = convex_hull(ellipse);
        let bounds = egui::Rect::from_points(&corners);
        let outline = Outline { corners, bounds };
        for k in 0..72 {
            let dir = egui::Vec2::angled(std::f32::consts::TAU * k as f32 / 72.0);
            for size in [
                egui::vec2(70.0, 15.0),
                egui::vec2(200.0, 15.0),
                egui::vec2(10.0, 40.0),
            ] {
                let gap = 3.0;
                let p = outline.outside(dir, size, gap);
                let padded = |c: egui::Pos2| {
                    egui::Rect::from_center_size(c, size + egui::Vec2::splat(2.0 * gap))
                };
                assert!(
                    outline.clear_of(padded(p).shrink(0.01)),
                    "{dir:?} {size:?}: {p:?}"
                );
                let nearer = p - dir * 0.5;
                assert!(
                    !outline.clear_of(padded(nearer)),
                    "{dir:?} {size:?}: {nearer:?} clear"
                );
                // Along the ray from the centre.
                let along = (p - bounds.center()).normalized();
                assert!((along - dir).length() < 1e-3, "{along:?} along {dir:?}");
            }
        }
    }

    #[test]
    fn a_diamond_is_apart_from_a_rectangle_in_its_corner_gap() {
        // The rectangle lies inside the diamond's bounding box but outside the diamond: only an
        // edge of the diamond separates them.
        let outline = Outline {
            corners: convex_hull(vec![
                egui::pos2(0.0, -10.0),
                egui::pos2(10.0, 0.0),
                egui::pos2(0.0, 10.0),
                egui::pos2(-10.0, 0.0),
            ]),
            bounds: egui::Rect::from_min_max(egui::pos2(-10.0, -10.0), egui::pos2(10.0, 10.0)),
        };
        let corner = egui::Rect::from_min_max(egui::pos2(6.0, 6.0), egui::pos2(9.0, 9.0));
        assert!(outline.clear_of(corner));
        let over = egui::Rect::from_min_max(egui::pos2(4.0, 4.0), egui::pos2(9.0, 9.0));
        assert!(!outline.clear_of(over));
    }

    #[test]
    fn the_silhouette_points_are_on_the_ellipsoid_and_tangent_to_the_lines_of_sight() {
        let centre = Vec3::new(12.0, -8.0, 25.0);
        let axes = Mat3::from_cols(
            Vec3::new(50.0, 2.0, -1.0),
            Vec3::new(2.0, 45.0, 2.5),
            Vec3::new(-1.0, 2.5, 49.0),
        );
        let eye = centre + Vec3::new(-150.0, -120.0, -90.0);
        let points = silhouette(centre, axes, eye).expect("the eye is outside");
        let inverse = axes.inverse();
        for p in points {
            let u = inverse * (p - centre);
            assert!(
                (u.length() - 1.0).abs() < 1e-4,
                "on the ellipsoid: |u| = {}",
                u.length()
            );
            // The unit sphere's normal at u is u; the line of sight is tangent there.
            let sight = inverse * (p - eye);
            assert!(u.dot(sight).abs() < 1e-3 * sight.length(), "tangent");
        }
        assert!(
            silhouette(centre, axes, centre + Vec3::X).is_none(),
            "eye inside"
        );
        assert!(silhouette(centre, Mat3::ZERO, eye).is_none(), "degenerate");
    }
}
