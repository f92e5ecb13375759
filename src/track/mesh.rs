//! Graded finite-element mesh of the rail with nodes at every pad edge.
//!
//! Sleepers sit at x = (j + 1/2) L, j = -bays/2 .. bays/2 - 1; the rail runs from -bays L/2 to
//! +bays L/2 (see [`crate::scenario::MeshConfig`]). Break points are the rail ends, the pad edges
//! x_s +/- L_p/2 (the sleeper centre for a point support) and the fine-zone limits. Each interval
//! between break points is cut into equal elements no longer than the local target length
//! h(x) = h_fine for |x| <= x_fine and h(x) = min(h_coarse, h_fine + g (|x| - x_fine)) outside,
//! with g = [`GRADING_PER_M`], so neighbouring elements differ by about 10 % at most.

use crate::scenario::{MeshConfig, SupportConfig};

/// Growth of the target element length per metre beyond the fine zone (dimensionless, m/m).
pub const GRADING_PER_M: f64 = 0.1;

/// The rail nodes and which elements lie under which pad.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// Node positions in m, increasing.
    pub node_x_m: Vec<f64>,
    /// Sleeper centres in m, increasing.
    pub sleeper_x_m: Vec<f64>,
    /// For each sleeper, the elements (index e joins nodes e and e+1) under its pad; empty
    /// for a point support.
    pub pad_elements: Vec<Vec<usize>>,
    /// For each sleeper, the node at its centre for a point support, or the last node under its
    /// pad (its right pad edge) otherwise: the sleeper DOF is numbered right after this node.
    pub anchor_node: Vec<usize>,
}

impl Mesh {
    /// Build the mesh for the given support layout and mesh settings (already validated).
    pub fn build(mesh: &MeshConfig, support: &SupportConfig) -> Mesh {
        let spacing = support.sleeper_spacing_m;
        let half_width = 0.5 * support.pad_width_m;
        let half_track = 0.5 * mesh.bays as f64 * spacing;
        let first = -((mesh.bays / 2) as i64);
        let sleeper_x_m: Vec<f64> = (0..mesh.bays as i64)
            .map(|j| (first + j) as f64 * spacing + 0.5 * spacing)
            .collect();

        let mut pad_breaks: Vec<f64> = Vec::new();
        for &xs in &sleeper_x_m {
            if half_width > 0.0 {
                pad_breaks.push(xs - half_width);
                pad_breaks.push(xs + half_width);
            } else {
                pad_breaks.push(xs);
            }
        }
        let mut breaks = pad_breaks.clone();
        breaks.push(-half_track);
        breaks.push(half_track);
        // Fine-zone limits, unless so close to a pad edge that they would create a sliver.
        let h = mesh.element_length_m;
        for xf in [-mesh.fine_zone_half_length_m, mesh.fine_zone_half_length_m] {
            if xf.abs() < half_track && pad_breaks.iter().all(|&b| (b - xf).abs() > 0.5 * h) {
                breaks.push(xf);
            }
        }
        breaks.sort_by(f64::total_cmp);
        breaks.dedup_by(|a, b| (*a - *b).abs() < 1e-9);

        let target = |x: f64| {
            let d = x.abs() - mesh.fine_zone_half_length_m;
            if d <= 0.0 {
                h
            } else {
                (h + GRADING_PER_M * d).min(mesh.coarse_element_length_m)
            }
        };
        let mut node_x_m = vec![breaks[0]];
        for pair in breaks.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let mid = 0.5 * (a + b);
            let n = (((b - a) / target(mid)) - 1e-9).ceil().max(1.0) as usize;
            for i in 1..=n {
                node_x_m.push(if i == n {
                    b
                } else {
                    a + (b - a) * i as f64 / n as f64
                });
            }
        }

        let node_at = |x: f64| -> usize {
            let i = node_x_m.partition_point(|&v| v < x - 1e-9);
            i.min(node_x_m.len() - 1)
        };
        let mut pad_elements = Vec::with_capacity(sleeper_x_m.len());
        let mut anchor_node = Vec::with_capacity(sleeper_x_m.len());
        for &xs in &sleeper_x_m {
            if half_width > 0.0 {
                let left = node_at(xs - half_width);
                let right = node_at(xs + half_width);
                pad_elements.push((left..right).collect());
                anchor_node.push(right);
            } else {
                pad_elements.push(Vec::new());
                anchor_node.push(node_at(xs));
            }
        }
        Mesh {
            node_x_m,
            sleeper_x_m,
            pad_elements,
            anchor_node,
        }
    }

    /// Number of elements.
    pub fn n_elements(&self) -> usize {
        self.node_x_m.len() - 1
    }

    /// The element containing x (clamped to the rail) and the local coordinate xi in [0, 1].
    pub fn locate(&self, x_m: f64) -> (usize, f64) {
        let n = self.node_x_m.len();
        let x = x_m.clamp(self.node_x_m[0], self.node_x_m[n - 1]);
        let e = self.node_x_m.partition_point(|&v| v <= x).clamp(1, n - 1) - 1;
        let (a, b) = (self.node_x_m[e], self.node_x_m[e + 1]);
        (e, ((x - a) / (b - a)).clamp(0.0, 1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pad_edges_are_nodes_and_elements_respect_target() {
        let mesh = MeshConfig::default();
        let support = SupportConfig::default();
        let m = Mesh::build(&mesh, &support);
        for (s, &xs) in m.sleeper_x_m.iter().enumerate() {
            let els = &m.pad_elements[s];
            let left = m.node_x_m[els[0]];
            let right = m.node_x_m[els[els.len() - 1] + 1];
            assert!((left - (xs - 0.075)).abs() < 1e-12);
            assert!((right - (xs + 0.075)).abs() < 1e-12);
        }
        for w in m.node_x_m.windows(2) {
            let h = w[1] - w[0];
            assert!(h > 0.0 && h <= mesh.coarse_element_length_m + 1e-12);
            if w[0].abs().max(w[1].abs()) <= mesh.fine_zone_half_length_m + 1e-12 {
                assert!(h <= mesh.element_length_m + 1e-12, "{w:?}: h = {h}");
            }
        }
        let (e, xi) = m.locate(0.0);
        assert!(m.node_x_m[e] <= 0.0 && m.node_x_m[e + 1] >= 0.0 && (0.0..=1.0).contains(&xi));
    }
}
