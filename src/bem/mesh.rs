//! Boundary elements on the generator: continuous, isoparametric three-node (quadratic)
//! elements.
//!
//! The generator is cut at its *corners* (vertices where the direction turns by more than
//! the corner angle) and at the axis ends into smooth runs; each run is divided into
//! equal-length elements of at most the target length h = min(lambda / elements per
//! wavelength, maximum element length), their three nodes placed on the polyline at equal arc
//! length. Between corners an element's geometry is the parabola through its three nodes, so a
//! finely sampled curve (a sphere's meridian) is followed to O(h^3) and a straight run exactly.
//!
//! Quadratic rather than linear elements: the pressure and the geometry are both interpolated
//! to second order, so the error of a smooth field falls as h^3 instead of h^2 and about
//! three to four elements (six to eight nodes) per wavelength reach sub-percent powers,
//! which keeps the dense systems small (the cost of a frequency is N^3 in the nodes).
//!
//! The pressure is one value per node (continuous across elements, corners included). The
//! normal velocity is sampled per element and local node, so it may jump at a corner, where
//! the normal does: [`VelocitySample`] records where each sample sits on the generator.

use super::generator::{Generator, dist};

/// Quadratic shape functions at xi in [−1, 1]: N0 = xi (xi − 1)/2, N1 = 1 − xi^2,
/// N2 = xi (xi + 1)/2.
pub(crate) fn shape(xi: f64) -> [f64; 3] {
    [0.5 * xi * (xi - 1.0), 1.0 - xi * xi, 0.5 * xi * (xi + 1.0)]
}

/// Derivatives dN_a/dxi.
pub(crate) fn shape_derivative(xi: f64) -> [f64; 3] {
    [xi - 0.5, -2.0 * xi, xi + 0.5]
}

/// Where a velocity sample sits: on generator segment `segment` at parameter `t` in [0, 1],
/// with the element's outward normal there.
#[derive(Debug, Clone, Copy)]
pub(crate) struct VelocitySample {
    pub segment: usize,
    pub t: f64,
    pub normal: [f64; 2],
}

/// One quadratic element: its global node numbers, node positions (r, z) and the velocity
/// sample at each local node.
#[derive(Debug, Clone)]
pub(crate) struct Element {
    pub nodes: [usize; 3],
    pub points: [[f64; 2]; 3],
    pub samples: [VelocitySample; 3],
    /// Chord length (node 0 to 1 to 2), m, computed once (every row's element rule needs it).
    chord_m: f64,
}

/// A point of an element: position, outward unit normal and |dy/dxi|.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ElementPoint {
    pub position: [f64; 2],
    pub normal: [f64; 2],
    pub jacobian: f64,
}

impl Element {
    /// Position, normal and Jacobian at xi (`orientation` from the generator).
    pub fn point(&self, xi: f64, orientation: f64) -> ElementPoint {
        let n = shape(xi);
        let dn = shape_derivative(xi);
        let mut p = [0.0; 2];
        let mut d = [0.0; 2];
        for a in 0..3 {
            for k in 0..2 {
                p[k] += n[a] * self.points[a][k];
                d[k] += dn[a] * self.points[a][k];
            }
        }
        let j = (d[0] * d[0] + d[1] * d[1]).sqrt();
        ElementPoint {
            position: p,
            normal: [-orientation * d[1] / j, orientation * d[0] / j],
            jacobian: j,
        }
    }

    /// Chord length (node 0 to 1 to 2), m.
    pub fn length(&self) -> f64 {
        self.chord_m
    }
}

/// The boundary-element mesh of a generator at one element length.
#[derive(Debug, Clone)]
pub(crate) struct Mesh {
    /// Node positions (r, z), m.
    pub nodes: Vec<[f64; 2]>,
    /// Whether each node lies on the axis (ends of an open generator).
    pub on_axis: Vec<bool>,
    pub elements: Vec<Element>,
    pub orientation: f64,
}

impl Mesh {
    /// Mesh `generator` with elements of length at most `h_m`, cut at vertices turning by
    /// more than `corner_angle_rad`: each smooth run between breaks ([`run_breaks`]) gets
    /// ceil(length / h) equal elements ([`SmoothRun`]), its nodes numbered on from the
    /// previous run's last node ([`Mesh::add_run_nodes`]), then its elements
    /// ([`Mesh::add_run_elements`]).
    pub fn new(generator: &Generator, h_m: f64, corner_angle_rad: f64) -> Self {
        let nv = generator.points().len();
        let nseg = generator.segment_count();
        let closed = generator.is_closed();
        let breaks = run_breaks(generator, corner_angle_rad);
        let seg_len: Vec<f64> = (0..nseg)
            .map(|i| {
                let (a, b) = generator.segment(i);
                dist(a, b)
            })
            .collect();
        let nruns = if closed {
            breaks.len()
        } else {
            breaks.len() - 1
        };
        let mut mesh = Self {
            nodes: Vec::new(),
            on_axis: Vec::new(),
            elements: Vec::new(),
            orientation: generator.orientation(),
        };
        for run in 0..nruns {
            let v0 = breaks[run];
            let v1 = if run + 1 < breaks.len() {
                breaks[run + 1]
            } else {
                breaks[0] + nv
            };
            // The segments of the run: v0 .. v1 (mod nv).
            let smooth = SmoothRun::new((v0..v1).map(|s| s % nseg).collect(), &seg_len);
            // A closed generator with a single run needs two elements so that no element
            // meets itself.
            let min_ne = if closed && nruns == 1 { 2 } else { 1 };
            let ne = ((smooth.total_m / h_m).ceil() as usize).max(min_ne);
            let samples = smooth.node_samples(ne);
            let ends = RunEnds {
                first: run == 0,
                last: run + 1 == nruns,
                closed,
            };
            let ids = mesh.add_run_nodes(generator, &samples, ends);
            mesh.add_run_elements(&ids, &samples);
        }
        mesh
    }

    /// Number and place the nodes 0..=2 ne of a run (`samples`: where each sits on the
    /// generator): node 0 is the previous run's last node, the last node of a closed
    /// generator's last run is the mesh's first node; the two ends of an open generator are
    /// put on the axis (r = 0). Returns the run's node numbers.
    fn add_run_nodes(
        &mut self,
        generator: &Generator,
        samples: &[(usize, f64)],
        ends: RunEnds,
    ) -> Vec<usize> {
        let last = samples.len() - 1;
        let mut ids = Vec::with_capacity(samples.len());
        for (j, &(seg, t)) in samples.iter().enumerate() {
            let id = if j == 0 && !self.nodes.is_empty() {
                self.nodes.len() - 1
            } else if j == last && ends.closed && ends.last {
                0
            } else {
                let (a, b) = generator.segment(seg);
                let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
                let axis = !ends.closed && ((ends.first && j == 0) || (ends.last && j == last));
                self.nodes.push(if axis { [0.0, p[1]] } else { p });
                self.on_axis.push(axis);
                self.nodes.len() - 1
            };
            ids.push(id);
        }
        ids
    }

    /// The run's elements: element e on its nodes 2e, 2e + 1, 2e + 2, each local node's
    /// velocity sample at the node's place on the generator with the element's outward normal
    /// there (xi = -1, 0, 1).
    fn add_run_elements(&mut self, ids: &[usize], samples: &[(usize, f64)]) {
        for e in 0..(ids.len() - 1) / 2 {
            let nodes = [ids[2 * e], ids[2 * e + 1], ids[2 * e + 2]];
            let points = nodes.map(|n| self.nodes[n]);
            let mut el = Element {
                nodes,
                points,
                samples: [VelocitySample {
                    segment: 0,
                    t: 0.0,
                    normal: [0.0; 2],
                }; 3],
                chord_m: dist(points[0], points[1]) + dist(points[1], points[2]),
            };
            for a in 0..3 {
                let (segment, t) = samples[2 * e + a];
                let xi = a as f64 - 1.0;
                let normal = el.point(xi, self.orientation).normal;
                el.samples[a] = VelocitySample { segment, t, normal };
            }
            self.elements.push(el);
        }
    }

    /// Number of velocity samples (three per element).
    pub fn velocity_count(&self) -> usize {
        3 * self.elements.len()
    }
}

/// Where a run sits in the generator: whether it is the first or the last run, and whether
/// the generator is closed (else its two ends are on the axis).
#[derive(Debug, Clone, Copy)]
struct RunEnds {
    first: bool,
    last: bool,
    closed: bool,
}

/// The vertices where the smooth runs start and end: the two ends of an open generator and
/// every corner, where the direction turns by more than `corner_angle_rad` (the angle between
/// the unit vectors of the segments before and after). A closed generator without corners
/// is one run from vertex 0.
fn run_breaks(generator: &Generator, corner_angle_rad: f64) -> Vec<usize> {
    let nv = generator.points().len();
    let nseg = generator.segment_count();
    let closed = generator.is_closed();
    let mut breaks: Vec<usize> = (0..nv)
        .filter(|&v| {
            let end = !closed && (v == 0 || v == nv - 1);
            end || {
                let prev = generator.segment((v + nseg - 1) % nseg);
                let next = generator.segment(v % nseg);
                let a = unit(prev.0, prev.1);
                let b = unit(next.0, next.1);
                let c = (a[0] * b[0] + a[1] * b[1]).clamp(-1.0, 1.0);
                c.acos() > corner_angle_rad
            }
        })
        .collect();
    if breaks.is_empty() {
        breaks.push(0);
    }
    breaks
}

/// A smooth run of generator segments, measured by arc length.
struct SmoothRun {
    /// Its segments, in order.
    segments: Vec<usize>,
    /// Their lengths, m.
    lengths: Vec<f64>,
    /// The run's length, m.
    total_m: f64,
}

impl SmoothRun {
    /// The run over `segments`, `seg_len` the lengths of all the generator's segments.
    fn new(segments: Vec<usize>, seg_len: &[f64]) -> Self {
        let lengths: Vec<f64> = segments.iter().map(|&s| seg_len[s]).collect();
        let total_m = lengths.iter().sum();
        Self {
            segments,
            lengths,
            total_m,
        }
    }

    /// The segment and its parameter t in [0, 1] at arc length `s` from the run's start.
    fn locate(&self, s: f64) -> (usize, f64) {
        let mut acc = 0.0;
        for (k, &l) in self.lengths.iter().enumerate() {
            if s <= acc + l || k + 1 == self.lengths.len() {
                return (self.segments[k], ((s - acc) / l).clamp(0.0, 1.0));
            }
            acc += l;
        }
        (self.segments[self.segments.len() - 1], 1.0)
    }

    /// The places of the 2 ne + 1 nodes of `ne` equal elements: node j at arc length
    /// total j / (2 ne), the two ends exactly at the run's first and last vertex.
    fn node_samples(&self, ne: usize) -> Vec<(usize, f64)> {
        let n = 2 * ne;
        (0..=n)
            .map(|j| {
                if j == 0 {
                    (self.segments[0], 0.0)
                } else if j == n {
                    (self.segments[self.segments.len() - 1], 1.0)
                } else {
                    self.locate(self.total_m * j as f64 / n as f64)
                }
            })
            .collect()
    }
}

fn unit(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let l = dist(a, b);
    [(b[0] - a[0]) / l, (b[1] - a[1]) / l]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_ring_is_cut_at_its_corners() {
        let g = Generator::closed(vec![[1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0]]).unwrap();
        let m = Mesh::new(&g, 0.3, 10f64.to_radians());
        // Each side of length 1 gets ceil(1 / 0.3) = 4 elements: 16 elements, 32 nodes.
        assert_eq!(m.elements.len(), 16);
        assert_eq!(m.nodes.len(), 32);
        // The mesh closes: the last element ends on node 0.
        assert_eq!(m.elements[15].nodes[2], 0);
        // Velocity samples at a corner carry each side's own normal.
        let e_last = &m.elements[3];
        let e_next = &m.elements[4];
        assert_eq!(e_last.nodes[2], e_next.nodes[0]);
        assert!((e_last.samples[2].normal[1] + 1.0).abs() < 1e-12);
        assert!((e_next.samples[0].normal[0] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn sphere_meridian_is_one_run_and_follows_the_circle() {
        let pts: Vec<[f64; 2]> = (0..=180)
            .map(|i| {
                let a = std::f64::consts::PI * i as f64 / 180.0;
                [a.sin(), a.cos()]
            })
            .collect();
        let g = Generator::open(pts).unwrap();
        let m = Mesh::new(&g, 0.2, 10f64.to_radians());
        assert!(m.on_axis[0] && m.on_axis[m.nodes.len() - 1]);
        assert_eq!(m.on_axis.iter().filter(|&&a| a).count(), 2);
        for e in &m.elements {
            for xi in [-0.7, 0.0, 0.4] {
                let p = e.point(xi, m.orientation);
                let r = p.position[0].hypot(p.position[1]);
                assert!((r - 1.0).abs() < 1e-3, "{r}");
                // Outward normal is radial.
                let dot = p.normal[0] * p.position[0] + p.normal[1] * p.position[1];
                assert!(dot > 0.999 * r, "{dot}");
            }
        }
    }
}
