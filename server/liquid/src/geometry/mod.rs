//! Container geometry: a validated closed cavity mesh and exact queries on it.
//! (Work in progress: the signatures below are the contract the world is written against.)

use glam::DVec3;

/// A plane `normal · x = offset`, normal unit and pointing out of the cavity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    pub normal: DVec3,
    pub offset: f64,
}

/// A sphere enclosing the cavity (thesis section 2: centre C, radius r).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub center: DVec3,
    pub radius: f64,
}

/// The open part of the cavity: one planar polygon made of the mouth faces.
#[derive(Clone, Debug, PartialEq)]
pub struct Mouth {
    /// Boundary loop in order (counter-clockwise seen from outside, i.e. from along `normal`).
    pub boundary: Vec<DVec3>,
    /// Vertex indices of `boundary` in the cavity's vertex list.
    pub boundary_indices: Vec<u32>,
    /// Outward unit normal of the mouth plane.
    pub normal: DVec3,
    pub centroid: DVec3,
    pub area: f64,
}

/// Where a segment first enters a convex cavity from outside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentEntry {
    /// Fraction of the segment, in [0, 1].
    pub t: f64,
    /// Index of the face it enters through.
    pub face: u32,
    /// Whether that face belongs to the mouth (capture) or the wall (a hit).
    pub through_mouth: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub enum MeshError {
    Todo,
}

impl std::fmt::Display for MeshError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{self:?}")
    }
}
impl std::error::Error for MeshError {}

/// A closed, consistently oriented (outward normals) triangle mesh in the container's local
/// frame (metres), with its mouth faces marked. Immutable once validated.
#[derive(Clone, Debug)]
pub struct Cavity {
    _private: (),
}

#[allow(unused_variables)]
impl Cavity {
    /// Validates and builds. `mouth_faces` are indices into `triangles`.
    pub fn new(
        vertices: Vec<DVec3>,
        triangles: Vec<[u32; 3]>,
        mouth_faces: Vec<u32>,
        require_convex: bool,
    ) -> Result<Cavity, MeshError> {
        todo!()
    }
    pub fn vertices(&self) -> &[DVec3] {
        todo!()
    }
    pub fn triangles(&self) -> &[[u32; 3]] {
        todo!()
    }
    pub fn is_mouth_face(&self, face: u32) -> bool {
        todo!()
    }
    pub fn face_planes(&self) -> &[Plane] {
        todo!()
    }
    pub fn volume(&self) -> f64 {
        todo!()
    }
    pub fn centroid(&self) -> DVec3 {
        todo!()
    }
    pub fn bounding_sphere(&self) -> Sphere {
        todo!()
    }
    pub fn mouth(&self) -> &Mouth {
        todo!()
    }
    /// Min and max of `up · v` over the vertices. `up` is a unit vector in the local frame.
    pub fn height_range(&self, up: DVec3) -> (f64, f64) {
        todo!()
    }
    /// Exact volume of the cavity where `up · x <= h`.
    pub fn volume_below(&self, up: DVec3, h: f64) -> f64 {
        todo!()
    }
    /// Exact area of the cross-section `up · x = h` (the derivative of `volume_below`).
    pub fn section_area(&self, up: DVec3, h: f64) -> f64 {
        todo!()
    }
    /// Exact inverse of `volume_below`; `v` is clamped to `[0, volume]`.
    pub fn level_for_volume(&self, up: DVec3, v: f64) -> f64 {
        todo!()
    }
    /// Outflow point F (eq. 2.2): the lowest mouth vertex along `up`, ties to the lowest index.
    pub fn outflow_point(&self, up: DVec3) -> DVec3 {
        todo!()
    }
    /// Maximum volume V_m at this orientation: the volume below F.
    pub fn max_volume(&self, up: DVec3) -> f64 {
        todo!()
    }
    /// Whether `p` is inside the (convex) cavity.
    pub fn contains(&self, p: DVec3) -> bool {
        todo!()
    }
    /// First entry of the segment `a → b` into the convex cavity, if `a` is outside.
    pub fn segment_entry(&self, a: DVec3, b: DVec3) -> Option<SegmentEntry> {
        todo!()
    }
    /// The cross-section polygon `up · x = h` of the convex cavity, in order, into `out`
    /// (cleared first; no allocation once `out` has capacity).
    pub fn section_polygon(&self, up: DVec3, h: f64, out: &mut Vec<DVec3>) {
        todo!()
    }
}

/// Built-in shapes. Local frame: origin at the centre of the base, +y along the axis, the mouth
/// at the top. All return validated cavities.
#[allow(unused_variables)]
pub mod shapes {
    use super::{Cavity, MeshError};
    use glam::DVec3;
    pub fn cylinder(radius: f64, height: f64, segments: u32) -> Result<Cavity, MeshError> {
        todo!()
    }
    pub fn frustum(bottom_radius: f64, top_radius: f64, height: f64, segments: u32) -> Result<Cavity, MeshError> {
        todo!()
    }
    /// An open-topped box, `size` = full extents (x, y, z); the base is centred on the origin.
    pub fn cuboid(size: DVec3) -> Result<Cavity, MeshError> {
        todo!()
    }
    /// A spherical cap of sphere radius `radius` and depth `depth` (<= 2·radius), opening up.
    pub fn bowl(radius: f64, depth: f64, segments: u32, rings: u32) -> Result<Cavity, MeshError> {
        todo!()
    }
    /// A solid of revolution from `(radius, height)` points bottom to top; the last point is
    /// the rim of the mouth. Must be convex for now.
    pub fn lathe(profile: &[(f64, f64)], segments: u32) -> Result<Cavity, MeshError> {
        todo!()
    }
}

/// How a container answers level and volume queries: the exact kernel or a table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LevelMethod {
    Exact,
    Table { directions: u32, levels: u32 },
}

/// The chosen method for one container, with its measured worst level error.
#[derive(Clone, Debug)]
pub struct LevelModel {
    _private: (),
}

#[allow(unused_variables)]
impl LevelModel {
    pub fn exact() -> LevelModel {
        todo!()
    }
    /// The cheapest method whose measured worst level error is within `budget_m` metres.
    pub fn choose(cavity: &Cavity, budget_m: f64) -> LevelModel {
        todo!()
    }
    pub fn method(&self) -> LevelMethod {
        todo!()
    }
    pub fn measured_error_m(&self) -> f64 {
        todo!()
    }
    pub fn volume_below(&self, cavity: &Cavity, up: DVec3, h: f64) -> f64 {
        todo!()
    }
    pub fn level_for_volume(&self, cavity: &Cavity, up: DVec3, v: f64) -> f64 {
        todo!()
    }
}
