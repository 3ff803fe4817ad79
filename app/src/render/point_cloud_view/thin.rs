//! Thinning a large cloud for drawing: each drawn point has a fixed cost (most of all on a
//! software rasteriser), while points closer than a few pixels overlap on screen anyway.

use super::CloudStats;

/// How many points are drawn before a cloud is thinned, and how finely (see
/// [`thin_for_drawing`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct DrawBudget {
    /// Clouds with more points than this are thinned for drawing.
    max_points: usize,
    /// The thinning grid's cell, as a fraction of the cloud's radius: on a sphere of radius r
    /// that is about `4π / fraction²` cells.
    cell_fraction: f32,
}

/// On a GPU: thin above 8,000 points, cells of 0.04 r (≈ 7,900 on a sphere, a few pixels apart
/// at any usual view size).
pub(super) const DRAW_BUDGET_GPU: DrawBudget = DrawBudget {
    max_points: 8000,
    cell_fraction: 0.04,
};

/// On a software rasteriser (`SwiftShader`, llvmpipe), where every drawn primitive has a fixed
/// cost whatever its size (BENCHMARKS.md, "Where a frame goes on software WebGL"): thin above
/// 3,000 points, cells of 0.065 r (≈ 3,000 on a sphere, still touching at the cloud view's
/// usual 300 px). The frame rate with a 50,000-point cloud: BENCHMARKS.md, "First frame and
/// frame rate" (e2e metric `fps_cloud_50k`).
pub(super) const DRAW_BUDGET_SOFTWARE: DrawBudget = DrawBudget {
    max_points: 3000,
    cell_fraction: 0.065,
};

/// Thin interleaved point vertices (`x, y, z, t`) for drawing: above the budget's points, one
/// (the latest) per cubic cell of the budget's fraction of the radius. Points in one cell
/// overlap on screen anyway, while each drawn point has a fixed cost on a software rasteriser,
/// so a 50,000-point cloud keeps the frame rate of a small one; an outlier keeps its own cell.
/// Returns the vertices and the number of points kept.
pub(super) fn thin_for_drawing(
    vertices: Vec<f32>,
    stats: &CloudStats,
    budget: DrawBudget,
) -> (Vec<f32>, usize) {
    let count = vertices.len() / 4;
    if count <= budget.max_points {
        return (vertices, count);
    }
    let cell = (stats.radius * budget.cell_fraction).max(1e-6);
    let mut latest: std::collections::HashMap<(i32, i32, i32), usize> =
        std::collections::HashMap::with_capacity(budget.max_points * 2);
    for (k, v) in vertices.chunks_exact(4).enumerate() {
        // Saturating float-to-int casts: huge coordinates land in the edge cells, never panic.
        let key = (
            ((v[0] - stats.centre.x) / cell).floor() as i32,
            ((v[1] - stats.centre.y) / cell).floor() as i32,
            ((v[2] - stats.centre.z) / cell).floor() as i32,
        );
        latest.insert(key, k);
    }
    let mut kept: Vec<usize> = latest.into_values().collect();
    kept.sort_unstable();
    let mut out = Vec::with_capacity(kept.len() * 4);
    for k in &kept {
        if let Some(v) = vertices.get(k * 4..k * 4 + 4) {
            out.extend_from_slice(v);
        }
    }
    (out, kept.len())
}

#[cfg(test)]
mod thin_tests {
    use super::{CloudStats, DRAW_BUDGET_GPU, DRAW_BUDGET_SOFTWARE, thin_for_drawing};
    use glam::Vec3;

    fn sphere(n: usize, r: f32) -> Vec<Vec3> {
        (0..n)
            .map(|k| {
                let z = 1.0 - 2.0 * (k as f32 + 0.5) / n as f32;
                let s = (1.0 - z * z).sqrt();
                let phi = k as f32 * 2.399_963;
                Vec3::new(s * phi.cos(), s * phi.sin(), z) * r + Vec3::new(10.0, -5.0, 20.0)
            })
            .collect()
    }

    fn vertices(points: &[Vec3]) -> Vec<f32> {
        points
            .iter()
            .enumerate()
            .flat_map(|(i, p)| [p.x, p.y, p.z, i as f32])
            .collect()
    }

    #[test]
    fn a_50k_sphere_is_thinned_to_about_8k_points_that_still_cover_it() {
        check_thinned_sphere(DRAW_BUDGET_GPU, 4_000..=12_000, 8.0);
    }

    #[test]
    fn on_a_software_rasteriser_to_about_3k_points_that_still_cover_it() {
        check_thinned_sphere(DRAW_BUDGET_SOFTWARE, 1_500..=4_500, 10.0);
    }

    #[test]
    fn an_outlier_keeps_its_own_cell() {
        let mut points = sphere(20_000, 48.0);
        let outlier = Vec3::new(10.0, -5.0, 20.0) + Vec3::new(0.3, 0.2, 0.1) * 48.0;
        points.insert(1234, outlier);
        let stats = CloudStats::of(&points);
        let (out, _) = thin_for_drawing(vertices(&points), &stats, DRAW_BUDGET_SOFTWARE);
        assert!(
            out.chunks_exact(4)
                .any(|v| Vec3::new(v[0], v[1], v[2]) == outlier)
        );
    }

    fn check_thinned_sphere(
        budget: super::DrawBudget,
        kept_range: std::ops::RangeInclusive<usize>,
        max_gap_deg: f32,
    ) {
        let points = sphere(50_000, 48.0);
        let stats = CloudStats::of(&points);
        let (out, kept) = thin_for_drawing(vertices(&points), &stats, budget);
        assert_eq!(out.len(), kept * 4);
        assert!(kept_range.contains(&kept), "kept {kept}");
        // Every kept point is an input point, on the sphere, in time order.
        let mut last = -1.0;
        for v in out.chunks_exact(4) {
            let p = Vec3::new(v[0], v[1], v[2]);
            assert!(((p - Vec3::new(10.0, -5.0, 20.0)).length() - 48.0).abs() < 1e-3);
            assert!(v[3] > last);
            last = v[3];
        }
        // No direction lost: every one of 100 probe directions has a kept point nearby.
        for probe in sphere(100, 1.0) {
            let d = (probe - Vec3::new(10.0, -5.0, 20.0)).normalize();
            let near = out.chunks_exact(4).any(|v| {
                let q = (Vec3::new(v[0], v[1], v[2]) - Vec3::new(10.0, -5.0, 20.0)).normalize();
                q.dot(d) > max_gap_deg.to_radians().cos()
            });
            assert!(near, "no point near {d}");
        }
    }

    #[test]
    fn small_clouds_are_drawn_whole() {
        let n = DRAW_BUDGET_GPU.max_points;
        let points = sphere(n, 48.0);
        let stats = CloudStats::of(&points);
        let (out, kept) = thin_for_drawing(vertices(&points), &stats, DRAW_BUDGET_GPU);
        assert_eq!(kept, n);
        assert_eq!(out, vertices(&points));
    }
}
