//! The cavity mesh: validation (closed, outward, planar single-polygon mouth, optionally convex)
//! and the quantities precomputed once from it (face planes, volume, centroid, enclosing sphere,
//! mouth loop, coplanar face groups for segment tests).

use std::collections::HashMap;

use glam::DVec3;

use super::face_runs::FaceRuns;
use super::mesh_error::MeshError;
use super::orientation::{Extent, FORESEEN, FaceMesh, Orientation, OrientationCache};
use super::primitives::{Mouth, Plane, Sphere};
use super::vertex_runs::VertexRuns;

/// Area below which a face counts as degenerate, relative to the squared mesh size: far below any
/// face a real tessellation produces, far above rounding noise.
const DEGENERATE_AREA: f64 = 1e-12;
/// Distance (relative to the mesh size) a vertex may stand off the mouth plane or outside a face
/// plane and still count as on it: absorbs the rounding of vertices computed with sin/cos.
const PLANE_TOLERANCE: f64 = 1e-9;

/// Faces sharing one plane (a flat wall split into triangles, the mouth fan), tested as one
/// plane by the segment clipper so that coplanar triangles never compete on rounding.
#[derive(Clone, Debug)]
pub(super) struct Facet {
    pub plane: Plane,
    pub through_mouth: bool,
    /// Range into `Cavity::facet_faces`.
    pub faces: std::ops::Range<usize>,
}

/// A closed, consistently oriented (outward normals) triangle mesh in the container's local
/// frame (metres), with its mouth faces marked. Immutable once validated.
#[derive(Clone, Debug)]
pub struct Cavity {
    pub(super) vertices: Vec<DVec3>,
    pub(super) triangles: Vec<[u32; 3]>,
    pub(super) is_mouth: Vec<bool>,
    pub(super) planes: Vec<Plane>,
    /// Each face's outward normal times its area, for the exact kernel.
    pub(super) area_vectors: Vec<DVec3>,
    /// The vertices in runs, for convexity checks and the lowest vertex.
    pub(super) runs: VertexRuns,
    /// The faces in runs, for the exact kernel's passes.
    pub(super) face_runs: FaceRuns,
    /// The mouth's boundary loop in runs, for the outflow point.
    pub(super) mouth_runs: VertexRuns,
    pub(super) facets: Vec<Facet>,
    pub(super) facet_faces: Vec<u32>,
    pub(super) volume: f64,
    pub(super) centroid: DVec3,
    pub(super) sphere: Sphere,
    pub(super) mouth: Mouth,
    /// Length scale for tolerances: the enclosing sphere's radius.
    pub(super) scale: f64,
    /// The last orientation the exact kernel was prepared for.
    pub(super) orientation: OrientationCache,
}

impl Cavity {
    /// Validates and builds. `mouth_faces` are indices into `triangles`.
    pub fn new(
        vertices: Vec<DVec3>,
        triangles: Vec<[u32; 3]>,
        mouth_faces: Vec<u32>,
        require_convex: bool,
    ) -> Result<Cavity, MeshError> {
        if let Some(v) = vertices.iter().position(|v| !v.is_finite()) {
            return Err(MeshError::NonFiniteVertex { vertex: v as u32 });
        }
        if triangles.is_empty() {
            return Err(MeshError::NoFaces);
        }
        let vertex_count = vertices.len() as u32;
        for (face, tri) in triangles.iter().enumerate() {
            if let Some(&index) = tri.iter().find(|&&i| i >= vertex_count) {
                return Err(MeshError::IndexOutOfRange {
                    face: face as u32,
                    index,
                    vertex_count,
                });
            }
        }
        let (lo, hi) = bounds(&vertices);
        let size = (hi - lo).length();
        let planes = face_planes(&vertices, &triangles, size)?;
        check_closed_and_oriented(&triangles)?;

        // Divergence theorem with tetrahedra to a reference point inside the bounds (keeps the
        // terms small, so the sum does not cancel catastrophically far from the origin).
        let reference = (lo + hi) * 0.5;
        let mut volume = 0.0;
        let mut moment = DVec3::ZERO;
        for tri in &triangles {
            let [a, b, c] = tri.map(|i| vertices[i as usize] - reference);
            let v = a.dot(b.cross(c)) / 6.0;
            volume += v;
            moment += v * (a + b + c) / 4.0;
        }
        if volume.is_nan() || volume <= DEGENERATE_AREA * size.powi(3) {
            return Err(MeshError::NotOutward {
                signed_volume: volume,
            });
        }
        let centroid = reference + moment / volume;

        let mut is_mouth = vec![false; triangles.len()];
        let mouth = mouth_polygon(&vertices, &triangles, &mouth_faces, &mut is_mouth, size)?;

        let (facets, facet_faces) = group_facets(&planes, &is_mouth, &mouth, size);
        let runs = VertexRuns::new(&vertices);
        if require_convex {
            check_convex(&vertices, &runs, &planes, &facets, &facet_faces, size)?;
        }
        let sphere = bounding_sphere(&vertices, (lo + hi) * 0.5);
        let mouth_runs = VertexRuns::new(&mouth.boundary);
        let area_vectors = triangles
            .iter()
            .map(|tri| {
                let [a, b, c] = tri.map(|i| vertices[i as usize]);
                0.5 * (b - a).cross(c - a)
            })
            .collect::<Vec<_>>();
        let face_runs = FaceRuns::new(&vertices, &triangles, &area_vectors);
        Ok(Cavity {
            vertices,
            triangles,
            is_mouth,
            planes,
            area_vectors,
            runs,
            face_runs,
            mouth_runs,
            facets,
            facet_faces,
            volume,
            centroid,
            scale: sphere.radius,
            sphere,
            mouth,
            orientation: OrientationCache::default(),
        })
    }

    pub fn vertices(&self) -> &[DVec3] {
        &self.vertices
    }

    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    pub fn is_mouth_face(&self, face: u32) -> bool {
        self.is_mouth.get(face as usize).copied().unwrap_or(false)
    }

    pub fn face_planes(&self) -> &[Plane] {
        &self.planes
    }

    pub fn volume(&self) -> f64 {
        self.volume
    }

    pub fn centroid(&self) -> DVec3 {
        self.centroid
    }

    pub fn bounding_sphere(&self) -> Sphere {
        self.sphere
    }

    pub fn mouth(&self) -> &Mouth {
        &self.mouth
    }

    /// Min and max of `up · v` over the vertices. `up` is a unit vector in the local frame.
    /// A non-finite `up` gives `(0, 0)`.
    pub fn height_range(&self, up: DVec3) -> (f64, f64) {
        let extent = self.lowest_and_range(up);
        (extent.lo, extent.hi)
    }

    /// The lowest vertex along `up` (the first of those tied; the first vertex for a
    /// non-finite `up`), as [`Cavity::extent`] finds it: the exact kernel's when it is
    /// oriented along `up`, else from the runs of vertices reaching lowest; it neither needs
    /// nor turns the kernel's orientation.
    pub fn lowest_vertex(&self, up: DVec3) -> DVec3 {
        if !up.is_finite() {
            return self.vertices[0];
        }
        if let Some(extent) = self.orientation.extent_if_prepared(up) {
            return extent.lowest;
        }
        self.vertices[self.runs.lowest(&self.vertices, up).0]
    }

    /// [`Cavity::extent`], from the exact kernel's orientation when `up` is finite (which it
    /// prepares, so a query along it next costs no more pass).
    fn lowest_and_range(&self, up: DVec3) -> Extent {
        if up.is_finite() {
            self.along(up, |o| o.extent)
        } else {
            self.extent(up)
        }
    }

    /// Runs `query` on the cavity prepared along finite `up` for the exact kernel: the cached
    /// orientation when the last query was along the same `up`, else after one pass over the
    /// mesh. The answer is a function of `up` alone, whichever way it was prepared.
    pub(super) fn along<R>(&self, up: DVec3, query: impl FnOnce(&mut Orientation) -> R) -> R {
        self.along_foreseeing(up, |_| [f64::NAN; FORESEEN], query)
    }

    /// [`Cavity::along`], a pass that prepares measuring on its way at the rises `foresee`
    /// finds from the extent (see `Orientation::prepare`).
    pub(super) fn along_foreseeing<R>(
        &self,
        up: DVec3,
        foresee: impl FnOnce(&Extent) -> [f64; FORESEEN],
        query: impl FnOnce(&mut Orientation) -> R,
    ) -> R {
        let prepare = |o: &mut Orientation| {
            let extent = self.extent(up);
            let rises = foresee(&extent);
            o.prepare(&self.face_mesh(), extent, up, rises);
        };
        self.orientation.with(up, prepare, query)
    }

    /// The mesh as the exact kernel reads it.
    pub(super) fn face_mesh(&self) -> FaceMesh<'_> {
        FaceMesh {
            vertices: &self.vertices,
            triangles: &self.triangles,
            area_vectors: &self.area_vectors,
            runs: &self.face_runs,
        }
    }

    /// How many times the exact kernel has prepared this cavity for a new orientation (one
    /// pass over the mesh each): what a container costs beyond its queries' streaming passes.
    pub fn orientation_passes(&self) -> u64 {
        self.orientation.passes()
    }

    /// The height range along `up` and the lowest vertex, which the clipper uses as its origin:
    /// the first vertex of the lowest height and the highest, as a scan of every vertex finds
    /// them, bit for bit, from the vertices' runs.
    pub(super) fn extent(&self, up: DVec3) -> Extent {
        if !up.is_finite() {
            return Extent {
                lo: 0.0,
                hi: 0.0,
                lowest: self.vertices[0],
            };
        }
        let ((lowest, lo), hi) = self.runs.extent(&self.vertices, up);
        Extent {
            lo,
            hi,
            lowest: self.vertices[lowest],
        }
    }
}

fn bounds(vertices: &[DVec3]) -> (DVec3, DVec3) {
    vertices
        .iter()
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(*v), hi.max(*v))
        })
}

fn face_planes(
    vertices: &[DVec3],
    triangles: &[[u32; 3]],
    size: f64,
) -> Result<Vec<Plane>, MeshError> {
    triangles
        .iter()
        .enumerate()
        .map(|(face, tri)| {
            let [a, b, c] = tri.map(|i| vertices[i as usize]);
            let cross = (b - a).cross(c - a);
            let area = 0.5 * cross.length();
            if area.is_nan() || area <= DEGENERATE_AREA * size * size {
                return Err(MeshError::DegenerateFace { face: face as u32 });
            }
            let normal = cross / (2.0 * area);
            Ok(Plane {
                normal,
                offset: normal.dot((a + b + c) / 3.0),
            })
        })
        .collect()
}

/// Every undirected edge must be used by exactly two faces, once in each direction.
fn check_closed_and_oriented(triangles: &[[u32; 3]]) -> Result<(), MeshError> {
    let mut directed: HashMap<(u32, u32), u32> = HashMap::with_capacity(triangles.len() * 3);
    let mut undirected: HashMap<(u32, u32), u32> = HashMap::with_capacity(triangles.len() * 3 / 2);
    for (face, tri) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            if let Some(&other_face) = directed.get(&(a, b)) {
                return Err(MeshError::InconsistentOrientation {
                    a,
                    b,
                    face: face as u32,
                    other_face,
                });
            }
            directed.insert((a, b), face as u32);
            *undirected.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    // Report the smallest offending edge so the message is deterministic.
    let mut bad: Vec<((u32, u32), u32)> = undirected.into_iter().filter(|&(_, n)| n != 2).collect();
    bad.sort_unstable();
    match bad.first() {
        None => Ok(()),
        Some(&((a, b), 1)) => Err(MeshError::OpenEdge { a, b }),
        Some(&((a, b), faces)) => Err(MeshError::NonManifoldEdge { a, b, faces }),
    }
}

fn mouth_polygon(
    vertices: &[DVec3],
    triangles: &[[u32; 3]],
    mouth_faces: &[u32],
    is_mouth: &mut [bool],
    size: f64,
) -> Result<Mouth, MeshError> {
    if mouth_faces.is_empty() {
        return Err(MeshError::NoMouth);
    }
    for &face in mouth_faces {
        match is_mouth.get_mut(face as usize) {
            Some(flag) if !*flag => *flag = true,
            _ => return Err(MeshError::BadMouthFace { face }),
        }
    }
    let mut area_vector = DVec3::ZERO;
    let mut weighted = DVec3::ZERO;
    for &face in mouth_faces {
        let [a, b, c] = triangles[face as usize].map(|i| vertices[i as usize]);
        let cross = 0.5 * (b - a).cross(c - a);
        area_vector += cross;
        weighted += cross.length() * (a + b + c) / 3.0;
    }
    let area = area_vector.length();
    if area.is_nan() || area <= DEGENERATE_AREA * size * size {
        // Mouth faces facing opposite ways cancel out: there is no single mouth plane.
        let face = mouth_faces[0];
        return Err(MeshError::NonPlanarMouth {
            face,
            vertex: triangles[face as usize][0],
        });
    }
    let normal = area_vector / area;
    let centroid = weighted
        / mouth_faces
            .iter()
            .map(|&f| face_area(vertices, triangles[f as usize]))
            .sum::<f64>();
    let offset = normal.dot(centroid);
    // Name the worst face: the one turned furthest from the mean plane, or standing furthest
    // off it, with its furthest vertex.
    let mut worst = (0.0, mouth_faces[0], 0u32, false);
    for &face in mouth_faces {
        let tri = triangles[face as usize];
        let [a, b, c] = tri.map(|i| vertices[i as usize]);
        let facing = (b - a).cross(c - a).normalize().dot(normal);
        let (vertex, off) = tri
            .iter()
            .map(|&i| (i, (normal.dot(vertices[i as usize]) - offset).abs()))
            .fold((tri[0], 0.0), |best, x| if x.1 > best.1 { x } else { best });
        let badness = (1.0 - facing).max(off / size);
        if badness > worst.0 {
            worst = (
                badness,
                face,
                vertex,
                facing <= 0.0 || off > PLANE_TOLERANCE * size,
            );
        }
    }
    if let (_, face, vertex, true) = worst {
        return Err(MeshError::NonPlanarMouth { face, vertex });
    }

    // Boundary edges: mouth-face edges whose reverse is not a mouth-face edge. They keep the mouth
    // faces' orientation, which is counter-clockwise seen from outside.
    let mut next: HashMap<u32, u32> = HashMap::new();
    let mut interior: HashMap<(u32, u32), ()> = HashMap::new();
    for &face in mouth_faces {
        let tri = triangles[face as usize];
        for k in 0..3 {
            interior.insert((tri[k], tri[(k + 1) % 3]), ());
        }
    }
    let mut boundary_edges = 0u32;
    let mut start = u32::MAX;
    for &(a, b) in interior.keys() {
        if !interior.contains_key(&(b, a)) {
            boundary_edges += 1;
            start = start.min(a);
            // Where two boundary edges leave one vertex (the mouth touches itself) one of them
            // is dropped here, so the walk below cannot cover every edge and reports it.
            next.insert(a, b);
        }
    }
    let mut boundary_indices = Vec::with_capacity(boundary_edges as usize);
    let mut at = start;
    while let Some(&b) = next.get(&at) {
        boundary_indices.push(at);
        at = b;
        if at == start || boundary_indices.len() > boundary_edges as usize {
            break;
        }
    }
    if at != start || boundary_indices.len() != boundary_edges as usize || boundary_edges < 3 {
        return Err(MeshError::MouthNotOnePolygon {
            boundary_edges,
            loop_edges: boundary_indices.len() as u32,
        });
    }
    let boundary = boundary_indices
        .iter()
        .map(|&i| vertices[i as usize])
        .collect();
    Ok(Mouth {
        boundary,
        boundary_indices,
        normal,
        centroid,
        area,
    })
}

fn face_area(vertices: &[DVec3], tri: [u32; 3]) -> f64 {
    let [a, b, c] = tri.map(|i| vertices[i as usize]);
    0.5 * (b - a).cross(c - a).length()
}

/// Every vertex on or behind every face plane. Coplanar faces are tested once, as their group;
/// runs of vertices wholly behind a plane are skipped ([`VertexRuns`]), paid once at load.
fn check_convex(
    vertices: &[DVec3],
    runs: &VertexRuns,
    planes: &[Plane],
    facets: &[Facet],
    facet_faces: &[u32],
    size: f64,
) -> Result<(), MeshError> {
    let tolerance = PLANE_TOLERANCE * size;
    for facet in facets {
        // A group's faces share its plane to within the tolerance: its first face stands for all.
        let face = facet_faces[facet.faces.start];
        let plane = planes[face as usize];
        if let Some((vertex, distance)) =
            runs.first_beyond(vertices, plane.normal, plane.offset, tolerance)
        {
            return Err(MeshError::NotConvex {
                face,
                vertex: vertex as u32,
                distance,
            });
        }
    }
    Ok(())
}

/// The smaller of two enclosing spheres: centred on the bounding box, and Ritter's.
fn bounding_sphere(vertices: &[DVec3], box_center: DVec3) -> Sphere {
    let radius_about = |c: DVec3| vertices.iter().map(|v| v.distance(c)).fold(0.0, f64::max);
    let boxed = Sphere {
        center: box_center,
        radius: radius_about(box_center),
    };

    let farthest = |from: DVec3| {
        vertices.iter().copied().fold(from, |best, v| {
            if v.distance(from) > best.distance(from) {
                v
            } else {
                best
            }
        })
    };
    let a = farthest(vertices[0]);
    let b = farthest(a);
    let mut center = (a + b) * 0.5;
    let mut radius = a.distance(b) * 0.5;
    for v in vertices {
        let d = v.distance(center);
        if d > radius {
            let grown = (radius + d) * 0.5;
            center += (*v - center) * ((grown - radius) / d);
            radius = grown;
        }
    }
    // Ritter's pass leaves the sphere enclosing every vertex up to rounding; make it exact.
    let ritter = Sphere {
        center,
        radius: radius_about(center),
    };
    if ritter.radius < boxed.radius {
        ritter
    } else {
        boxed
    }
}

/// Groups faces whose planes coincide: the mouth faces (validated coplanar) form one group with
/// the mouth plane; wall faces group by their plane rounded to `PLANE_TOLERANCE` (faces that
/// round apart just stay separate planes, which the clipper handles equally well).
fn group_facets(
    planes: &[Plane],
    is_mouth: &[bool],
    mouth: &Mouth,
    size: f64,
) -> (Vec<Facet>, Vec<u32>) {
    let quantum = PLANE_TOLERANCE * size;
    let key = |p: &Plane| {
        let q = |x: f64| (x / PLANE_TOLERANCE).round() as i64;
        (
            q(p.normal.x),
            q(p.normal.y),
            q(p.normal.z),
            (p.offset / quantum).round() as i64,
        )
    };
    let mut walls: HashMap<(i64, i64, i64, i64), usize> = HashMap::new();
    let mut groups: Vec<(Plane, bool, Vec<u32>)> = vec![(
        Plane {
            normal: mouth.normal,
            offset: mouth.normal.dot(mouth.centroid),
        },
        true,
        Vec::new(),
    )];
    for (face, plane) in planes.iter().enumerate() {
        let group = if is_mouth[face] {
            0
        } else {
            *walls.entry(key(plane)).or_insert_with(|| {
                groups.push((*plane, false, Vec::new()));
                groups.len() - 1
            })
        };
        groups[group].2.push(face as u32);
    }
    let mut facet_faces = Vec::with_capacity(planes.len());
    let facets = groups
        .into_iter()
        .map(|(plane, through_mouth, faces)| {
            let start = facet_faces.len();
            facet_faces.extend(faces);
            Facet {
                plane,
                through_mouth,
                faces: start..facet_faces.len(),
            }
        })
        .collect();
    (facets, facet_faces)
}
