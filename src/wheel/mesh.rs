//! Mesh of the cross-section: 6-node (quadratic) triangles from a constrained Delaunay
//! triangulation with Ruppert-type refinement (the `spade` crate), plus midside nodes.
//!
//! Why triangles: a wheel section (tapered web, fillets, flange) is not a union of a few
//! quadrilateral blocks, and a refined constrained Delaunay triangulation meshes any valid
//! polygon with a guaranteed minimum angle (30 degrees requested) and a bounded area, so the
//! thin web is filled with well-shaped elements without hand-made blocking. Quadratic
//! triangles (complete second-order fields) bend well with two elements through a plate's
//! thickness, which linear elements do not (shear locking).
//!
//! Element size h: every triangle's area is at most that of the equilateral triangle of
//! side h (sqrt(3)/4 h^2). All polygon edges are straight, so midside nodes sit at the
//! midpoints and the geometric map of each element is affine (constant Jacobian).

use super::WheelError;
use super::section::{BoundaryPart, WheelSection};
use spade::{
    AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation,
};
use std::collections::{BTreeMap, HashSet};

/// Smallest angle (degrees) the refinement enforces.
pub const MIN_ANGLE_DEG: f64 = 30.0;

/// One edge of the section's boundary in the mesh: three nodes (start, midside, end) in the
/// polygon's counter-clockwise order, the outward unit normal (n_r, n_z) and its part.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryEdge {
    /// Node indices: start, midside, end.
    pub nodes: [usize; 3],
    /// Outward unit normal (n_r, n_z).
    pub normal: [f64; 2],
    /// Which part of the wheel.
    pub part: BoundaryPart,
}

/// The finite-element mesh of a section.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelMesh {
    /// Node positions (r, z) in m: the triangle corners first, then the midside nodes.
    pub nodes: Vec<[f64; 2]>,
    /// Elements: corners counter-clockwise (0, 1, 2), then the midside nodes of edges
    /// 0-1, 1-2 and 2-0.
    pub elements: Vec<[usize; 6]>,
    /// The boundary edges in order along the polygon (counter-clockwise), starting on the
    /// polygon's first edge.
    pub boundary: Vec<BoundaryEdge>,
}

fn on_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2], tol: f64) -> Option<f64> {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let t = ((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / len2;
    let q = [a[0] + t * d[0], a[1] + t * d[1]];
    let dist = (p[0] - q[0]).hypot(p[1] - q[1]);
    (dist <= tol && (-1e-9..=1.0 + 1e-9).contains(&t)).then_some(t)
}

/// The triangulation type of the section.
type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

/// The constrained Delaunay triangulation of the section's polygon, refined until every
/// triangle's area is at most sqrt(3)/4 h^2 and its angles at least [`MIN_ANGLE_DEG`], with
/// the indices of the faces outside the polygon. Refused when the polygon cannot be
/// triangulated or the refinement needs more than 20 area / max area + 100 vertices per
/// polygon vertex + 1000 added vertices (the budget keeps a degenerate section from running
/// away).
fn refined_triangulation(
    section: &WheelSection,
    h_m: f64,
) -> Result<(Cdt, HashSet<usize>), WheelError> {
    let verts = section.vertices();
    let mut cdt = Cdt::new();
    cdt.add_constraint_edges(verts.iter().map(|v| Point2::new(v[0], v[1])), true)
        .map_err(|e| WheelError::Mesh(format!("triangulation of the section: {e:?}")))?;
    let (area, _) = section.area_and_volume();
    let max_area = 3f64.sqrt() / 4.0 * h_m * h_m;
    let budget = (20.0 * area / max_area) as usize + 100 * verts.len() + 1000;
    let params = RefinementParameters::<f64>::new()
        .exclude_outer_faces(true)
        .with_max_allowed_area(max_area)
        .with_angle_limit(AngleLimit::from_deg(MIN_ANGLE_DEG))
        .with_max_additional_vertices(budget);
    let result = cdt.refine(params);
    if !result.refinement_complete {
        return Err(WheelError::Mesh(format!(
            "mesh refinement did not complete within {budget} added vertices (element size \
             {h_m} m)"
        )));
    }
    let excluded = result.excluded_faces.iter().map(|f| f.index()).collect();
    Ok((cdt, excluded))
}

/// The linear triangles of the section: corner positions (r, z) in m and triangles on them.
struct CornerMesh {
    nodes: Vec<[f64; 2]>,
    triangles: Vec<[usize; 3]>,
}

/// The triangles inside the section, counter-clockwise, on their corner nodes numbered in
/// spade's vertex order of first use (deterministic for the same input).
fn corner_triangles(cdt: &Cdt, excluded: &HashSet<usize>) -> Result<CornerMesh, WheelError> {
    let mut corner_of = vec![usize::MAX; cdt.num_vertices()];
    let mut nodes: Vec<[f64; 2]> = Vec::new();
    let mut tris: Vec<[usize; 3]> = Vec::new();
    for face in cdt.inner_faces() {
        if excluded.contains(&face.fix().index()) {
            continue;
        }
        let vs = face.vertices();
        let mut t = [0usize; 3];
        for (k, v) in vs.iter().enumerate() {
            let i = v.fix().index();
            if corner_of[i] == usize::MAX {
                corner_of[i] = nodes.len();
                let p = v.position();
                nodes.push([p.x, p.y]);
            }
            t[k] = corner_of[i];
        }
        let (a, b, c) = (nodes[t[0]], nodes[t[1]], nodes[t[2]]);
        let area2 = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
        if area2 < 0.0 {
            t.swap(1, 2);
        }
        tris.push(t);
    }
    if tris.is_empty() {
        return Err(WheelError::Mesh("the mesh has no element".into()));
    }
    Ok(CornerMesh {
        nodes,
        triangles: tris,
    })
}

/// The 6-node elements of the triangles: one midside node per edge at its midpoint (the
/// edges are straight), shared by the two triangles of an interior edge, numbered after the
/// corners in order of first use.
fn add_midside_nodes(nodes: &mut Vec<[f64; 2]>, tris: &[[usize; 3]]) -> Vec<[usize; 6]> {
    let mut mid: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    let mut elements = Vec::with_capacity(tris.len());
    for t in tris {
        let mut e = [t[0], t[1], t[2], 0, 0, 0];
        for (k, (i, j)) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])]
            .into_iter()
            .enumerate()
        {
            let key = (i.min(j), i.max(j));
            let id = *mid.entry(key).or_insert_with(|| {
                let (a, b) = (nodes[i], nodes[j]);
                nodes.push([(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]);
                nodes.len() - 1
            });
            e[3 + k] = id;
        }
        elements.push(e);
    }
    elements
}

/// The boundary edges: element edges used by one element only, each assigned to the polygon
/// edge it lies on (tolerance 1e-9 of the section's size), with its outward normal and part,
/// in order along the polygon from its first edge. An edge on no polygon edge is an error.
fn boundary_edges(
    section: &WheelSection,
    nodes: &[[f64; 2]],
    elements: &[[usize; 6]],
) -> Result<Vec<BoundaryEdge>, WheelError> {
    let verts = section.vertices();
    let size = verts
        .iter()
        .flat_map(|v| v.iter())
        .fold(0.0f64, |m, &x| m.max(x.abs()));
    let tol = 1e-9 * size;
    let mut uses: BTreeMap<(usize, usize), (usize, usize, usize)> = BTreeMap::new();
    let mut count: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    for e in elements {
        for (i, j, m) in [(e[0], e[1], e[3]), (e[1], e[2], e[4]), (e[2], e[0], e[5])] {
            let key = (i.min(j), i.max(j));
            *count.entry(key).or_insert(0) += 1;
            uses.insert(key, (i, j, m));
        }
    }
    let n_poly = verts.len();
    let mut per_edge: Vec<Vec<(f64, BoundaryEdge)>> = vec![Vec::new(); n_poly];
    for (key, c) in &count {
        if *c != 1 {
            continue;
        }
        // Element edges are counter-clockwise in their element, so a boundary edge runs
        // counter-clockwise along the section.
        let (i, j, m) = uses[key];
        let (a, b) = (nodes[i], nodes[j]);
        let pe = (0..n_poly).find(|&k| {
            let (p, q) = (verts[k], verts[(k + 1) % n_poly]);
            on_segment(a, p, q, tol).is_some() && on_segment(b, p, q, tol).is_some()
        });
        let Some(pe) = pe else {
            return Err(WheelError::Mesh(format!(
                "boundary edge ({:.6}, {:.6})-({:.6}, {:.6}) lies on no polygon edge",
                a[0], a[1], b[0], b[1]
            )));
        };
        let (p, q) = (verts[pe], verts[(pe + 1) % n_poly]);
        let d = [b[0] - a[0], b[1] - a[1]];
        let len = d[0].hypot(d[1]);
        let t = on_segment(a, p, q, tol).unwrap_or(0.0);
        per_edge[pe].push((
            t,
            BoundaryEdge {
                nodes: [i, m, j],
                normal: [d[1] / len, -d[0] / len],
                part: section.parts()[pe],
            },
        ));
    }
    let mut boundary = Vec::new();
    for mut list in per_edge {
        list.sort_by(|x, y| x.0.total_cmp(&y.0));
        boundary.extend(list.into_iter().map(|(_, e)| e));
    }
    Ok(boundary)
}

impl WheelMesh {
    /// Mesh `section` with element size `h_m` (see the module documentation): the refined
    /// triangulation (`refined_triangulation`), its triangles on numbered corner nodes
    /// (`corner_triangles`), the midside nodes (`add_midside_nodes`) and the boundary
    /// edges in order along the polygon (`boundary_edges`).
    pub fn new(section: &WheelSection, h_m: f64) -> Result<Self, WheelError> {
        let (cdt, excluded) = refined_triangulation(section, h_m)?;
        let CornerMesh {
            mut nodes,
            triangles,
        } = corner_triangles(&cdt, &excluded)?;
        let elements = add_midside_nodes(&mut nodes, &triangles);
        let boundary = boundary_edges(section, &nodes, &elements)?;
        Ok(Self {
            nodes,
            elements,
            boundary,
        })
    }

    /// Nodes on the bore (every node of a boundary edge of part `bore`), sorted.
    pub fn bore_nodes(&self) -> Vec<usize> {
        let mut v: Vec<usize> = self
            .boundary
            .iter()
            .filter(|e| e.part == BoundaryPart::Bore)
            .flat_map(|e| e.nodes)
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// The node at `p` (within 1e-9 of the section's size), if any.
    pub fn node_at(&self, p: [f64; 2]) -> Option<usize> {
        let size = self
            .nodes
            .iter()
            .flat_map(|v| v.iter())
            .fold(0.0f64, |m, &x| m.max(x.abs()));
        self.nodes
            .iter()
            .position(|q| (q[0] - p[0]).hypot(q[1] - p[1]) <= 1e-9 * size)
    }

    /// The smallest interior angle of any element, in degrees.
    pub fn min_angle_deg(&self) -> f64 {
        let mut m = 180.0f64;
        for e in &self.elements {
            for k in 0..3 {
                let (a, b, c) = (
                    self.nodes[e[k]],
                    self.nodes[e[(k + 1) % 3]],
                    self.nodes[e[(k + 2) % 3]],
                );
                let u = [b[0] - a[0], b[1] - a[1]];
                let v = [c[0] - a[0], c[1] - a[1]];
                let cos = (u[0] * v[0] + u[1] * v[1]) / (u[0].hypot(u[1]) * v[0].hypot(v[1]));
                m = m.min(cos.clamp(-1.0, 1.0).acos().to_degrees());
            }
        }
        m
    }

    /// The element containing point `p` and the area coordinates of `p` in it (a point on
    /// a shared edge goes to the first element found).
    pub fn locate(&self, p: [f64; 2]) -> Option<(usize, [f64; 3])> {
        for (k, e) in self.elements.iter().enumerate() {
            let (a, b, c) = (self.nodes[e[0]], self.nodes[e[1]], self.nodes[e[2]]);
            let det = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
            let l2 = ((p[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (p[1] - a[1])) / det;
            let l3 = ((b[0] - a[0]) * (p[1] - a[1]) - (p[0] - a[0]) * (b[1] - a[1])) / det;
            let l1 = 1.0 - l2 - l3;
            let eps = -1e-9;
            if l1 >= eps && l2 >= eps && l3 >= eps {
                return Some((k, [l1, l2, l3]));
            }
        }
        None
    }
}
