//! Concave cavities as trees of convex regions (section 4, generalised from the thesis's chain
//! to any tree). Each region is a convex [`Cavity`] whose "mouth" is its opening towards its
//! parent: the real mouth for the root (the mouth region), the connection face to the parent
//! for every other region. So a non-root region's `outflow_point(up)` is the connection
//! outflow point of its parent face (its lowest vertex, section 4), and every per-cavity query
//! (volume below, level for volume, section polygon) works per region unchanged. The faces a
//! region shares with its children are ordinary wall faces of its cavity, found by geometry
//! and recorded here so that capture can treat them as interior.
//!
//! A convex container is a tree of one region: the world has one code path.

use glam::DVec3;

use super::mesh::Cavity;
use super::mesh_error::MeshError;
use super::primitives::Sphere;

/// Marks a face that is no connection face.
const NO_CONNECTION: u32 = u32::MAX;
/// Distance (relative to the region's size) a face's vertex may stand off a connection plane.
const PLANE_TOLERANCE: f64 = 1e-7;
/// Relative difference allowed between the areas (and volumes) that must match.
const MATCH_TOLERANCE: f64 = 1e-6;

/// One convex region of a concave cavity.
#[derive(Clone, Debug)]
pub struct Region {
    /// Convex, closed; its mouth is the real mouth (root) or the face to the parent.
    pub cavity: Cavity,
    pub parent: Option<u32>,
    /// The connection to the parent (`None` for the root).
    pub parent_connection: Option<u32>,
    pub children: Vec<u32>,
    /// For each face of `cavity`: the connection it belongs to, or `NO_CONNECTION`.
    face_connection: Vec<u32>,
}

/// A planar connection face between a region and its parent.
#[derive(Clone, Debug)]
pub struct Connection {
    pub parent: u32,
    pub child: u32,
    /// Boundary loop in the container frame (the child's parent-face boundary).
    pub polygon: Vec<DVec3>,
    /// Unit normal from the child into the parent.
    pub normal: DVec3,
    pub area: f64,
}

/// A concave cavity: convex regions joined by planar connection faces, a tree rooted at the
/// region with the mouth (region 0 after building: regions are reordered root first only if
/// given so; the root index is [`RegionTree::root`]).
#[derive(Clone, Debug)]
pub struct RegionTree {
    regions: Vec<Region>,
    connections: Vec<Connection>,
    root: u32,
    volume: f64,
    sphere: Sphere,
}

/// Why regions cannot make a concave cavity; each names the region (and face or vertex).
#[derive(Clone, Debug, PartialEq)]
pub enum RegionError {
    /// No regions were given.
    NoRegions,
    /// A region's mesh is not a valid convex cavity (`NotConvex` names the face and vertex).
    Region { region: u32, error: MeshError },
    /// A built-in shape's parameters are unusable.
    Shape(MeshError),
    /// `parents` and the regions differ in length.
    ParentCount { regions: u32, parents: u32 },
    /// A parent index is out of range or the region itself.
    BadParent { region: u32, parent: u32 },
    /// Not exactly one region without a parent (the mouth region).
    Roots { count: u32 },
    /// Following parents from `region` never reaches the root.
    Cycle { region: u32 },
    /// The region's parent face is not covered by faces of its parent in the same plane.
    ConnectionNotMatched {
        region: u32,
        parent: u32,
        child_area: f64,
        parent_area: f64,
    },
    /// A vertex of the region's parent face lies off the parent's connection faces' plane.
    ConnectionNotPlanar {
        region: u32,
        parent: u32,
        vertex: u32,
        distance: f64,
    },
    /// The regions' volumes do not add up to the whole cavity's.
    VolumeMismatch { regions: f64, whole: f64 },
}

impl std::fmt::Display for RegionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RegionError::NoRegions => write!(f, "no regions were given"),
            RegionError::Region { region, error } => write!(f, "region {region}: {error}"),
            RegionError::Shape(error) => write!(f, "{error}"),
            RegionError::ParentCount { regions, parents } => {
                write!(f, "{regions} regions but {parents} parent entries")
            }
            RegionError::BadParent { region, parent } => {
                write!(f, "region {region}: parent {parent} is not another region")
            }
            RegionError::Roots { count } => write!(
                f,
                "exactly one region (the mouth region) must have no parent, but {count} have none"
            ),
            RegionError::Cycle { region } => {
                write!(f, "region {region}: its parents form a cycle")
            }
            RegionError::ConnectionNotMatched {
                region,
                parent,
                child_area,
                parent_area,
            } => write!(
                f,
                "region {region}: its connection face to region {parent} ({child_area:e} m^2) is \
                 not matched by faces of region {parent} in the same plane ({parent_area:e} m^2)"
            ),
            RegionError::ConnectionNotPlanar {
                region,
                parent,
                vertex,
                distance,
            } => write!(
                f,
                "region {region}: vertex {vertex} of its connection face to region {parent} is \
                 {distance:e} m off the face's plane"
            ),
            RegionError::VolumeMismatch { regions, whole } => write!(
                f,
                "the regions' volumes add up to {regions:e} m^3, the whole cavity's is {whole:e} m^3"
            ),
        }
    }
}

impl std::error::Error for RegionError {}

impl RegionTree {
    /// A convex cavity: one region.
    pub fn single(cavity: Cavity) -> RegionTree {
        let faces = cavity.triangles().len();
        let volume = cavity.volume();
        let sphere = cavity.bounding_sphere();
        RegionTree {
            regions: vec![Region {
                cavity,
                parent: None,
                parent_connection: None,
                children: Vec::new(),
                face_connection: vec![NO_CONNECTION; faces],
            }],
            connections: Vec::new(),
            root: 0,
            volume,
            sphere,
        }
    }

    /// Validates and builds: `cavities[i]` is region i (convex, its mouth faces being the real
    /// mouth for the root and the face to its parent otherwise), `parents[i]` its parent.
    /// Each child's parent face must be covered exactly by faces of the parent in its plane.
    pub fn new(
        cavities: Vec<Cavity>,
        parents: Vec<Option<u32>>,
    ) -> Result<RegionTree, RegionError> {
        let n = cavities.len();
        if n == 0 {
            return Err(RegionError::NoRegions);
        }
        if parents.len() != n {
            return Err(RegionError::ParentCount {
                regions: n as u32,
                parents: parents.len() as u32,
            });
        }
        for (i, p) in parents.iter().enumerate() {
            if let Some(p) = *p
                && (p as usize >= n || p as usize == i)
            {
                return Err(RegionError::BadParent {
                    region: i as u32,
                    parent: p,
                });
            }
        }
        let roots: Vec<usize> = (0..n).filter(|&i| parents[i].is_none()).collect();
        if roots.len() != 1 {
            return Err(RegionError::Roots {
                count: roots.len() as u32,
            });
        }
        for start in 0..n {
            let mut at = start;
            let mut steps = 0;
            while let Some(p) = parents[at] {
                at = p as usize;
                steps += 1;
                if steps > n {
                    return Err(RegionError::Cycle {
                        region: start as u32,
                    });
                }
            }
        }
        for (i, c) in cavities.iter().enumerate() {
            if let Err(error) = check_convex(c) {
                return Err(RegionError::Region {
                    region: i as u32,
                    error,
                });
            }
        }
        let mut regions: Vec<Region> = cavities
            .into_iter()
            .enumerate()
            .map(|(i, cavity)| Region {
                face_connection: vec![NO_CONNECTION; cavity.triangles().len()],
                cavity,
                parent: parents[i],
                parent_connection: None,
                children: Vec::new(),
            })
            .collect();
        let mut connections = Vec::new();
        for child in 0..n {
            let Some(parent) = parents[child] else {
                continue;
            };
            let index = connections.len() as u32;
            let connection = match_connection(&regions, child, parent as usize)?;
            {
                let c = &mut regions[child];
                c.parent_connection = Some(index);
                for face in 0..c.face_connection.len() {
                    if c.cavity.is_mouth_face(face as u32) {
                        c.face_connection[face] = index;
                    }
                }
            }
            let p = &mut regions[parent as usize];
            for &face in &connection.1 {
                p.face_connection[face as usize] = index;
            }
            p.children.push(child as u32);
            connections.push(connection.0);
        }
        let volume = regions.iter().map(|r| r.cavity.volume()).sum();
        let sphere = enclosing_sphere(&regions);
        Ok(RegionTree {
            regions,
            connections,
            root: roots[0] as u32,
            volume,
            sphere,
        })
    }

    /// Checks that the regions' volumes add up to `whole` (m³), the cavity they split.
    pub fn check_volume(&self, whole: f64) -> Result<(), RegionError> {
        if (self.volume - whole).abs() > MATCH_TOLERANCE * whole.abs().max(self.volume) {
            return Err(RegionError::VolumeMismatch {
                regions: self.volume,
                whole,
            });
        }
        Ok(())
    }

    pub fn regions(&self) -> &[Region] {
        &self.regions
    }
    pub fn connections(&self) -> &[Connection] {
        &self.connections
    }
    /// The mouth region.
    pub fn root(&self) -> u32 {
        self.root
    }
    pub fn root_cavity(&self) -> &Cavity {
        &self.regions[self.root as usize].cavity
    }
    pub fn len(&self) -> usize {
        self.regions.len()
    }
    pub fn is_empty(&self) -> bool {
        self.regions.is_empty()
    }
    /// Total volume of the regions (m³).
    pub fn volume(&self) -> f64 {
        self.volume
    }
    /// A sphere enclosing every region.
    pub fn bounding_sphere(&self) -> Sphere {
        self.sphere
    }

    /// The connection face `face` of `region` belongs to (its parent face or a child's).
    pub fn face_connection(&self, region: usize, face: u32) -> Option<u32> {
        match self.regions[region].face_connection.get(face as usize) {
            Some(&c) if c != NO_CONNECTION => Some(c),
            _ => None,
        }
    }

    /// The region containing `p` (boundary included), if any.
    pub fn region_containing(&self, p: DVec3) -> Option<usize> {
        self.regions.iter().position(|r| r.cavity.contains(p))
    }

    pub fn contains(&self, p: DVec3) -> bool {
        self.region_containing(p).is_some()
    }

    /// Lowest point of the whole cavity along `up` (a vertex: the first of those tied, in
    /// region order), from the regions' orientations for the exact kernel.
    pub fn lowest_vertex(&self, up: DVec3) -> DVec3 {
        let lowest = self.regions.iter().map(|r| r.cavity.lowest_vertex(up));
        lowest
            .reduce(|a, b| if up.dot(b) < up.dot(a) { b } else { a })
            .unwrap_or(DVec3::ZERO)
    }

    /// Lowest and highest height of connection `c`'s face along `up`: low_ab and high_ab.
    pub fn connection_range(&self, c: usize, up: DVec3) -> (f64, f64) {
        self.connections[c].polygon.iter().fold(
            (f64::INFINITY, f64::NEG_INFINITY),
            |(lo, hi), v| {
                let h = up.dot(*v);
                (lo.min(h), hi.max(h))
            },
        )
    }
}

/// `Cavity::new` checks convexity only when asked; a region must be convex, so recheck with
/// the same rule on an already-built cavity (every vertex behind every face plane).
fn check_convex(cavity: &Cavity) -> Result<(), MeshError> {
    let scale = cavity.bounding_sphere().radius;
    let tolerance = 1e-9 * 2.0 * scale;
    for (face, plane) in cavity.face_planes().iter().enumerate() {
        let vertices = cavity.vertices();
        let beyond = cavity
            .runs
            .first_beyond(vertices, plane.normal, plane.offset, tolerance);
        if let Some((vertex, distance)) = beyond {
            return Err(MeshError::NotConvex {
                face: face as u32,
                vertex: vertex as u32,
                distance,
            });
        }
    }
    Ok(())
}

/// The child's parent face (its mouth) against the parent's faces in that plane facing the
/// other way: planar, and the same polygon (equal areas, every matched face inside it).
fn match_connection(
    regions: &[Region],
    child: usize,
    parent: usize,
) -> Result<(Connection, Vec<u32>), RegionError> {
    let c = &regions[child].cavity;
    let p = &regions[parent].cavity;
    let mouth = c.mouth();
    let normal = mouth.normal;
    let offset = normal.dot(mouth.centroid);
    let scale = c.bounding_sphere().radius.max(p.bounding_sphere().radius);
    let tolerance = PLANE_TOLERANCE * scale;
    let inside = |x: DVec3| {
        let n = mouth.boundary.len();
        (0..n).all(|k| {
            let (a, b) = (mouth.boundary[k], mouth.boundary[(k + 1) % n]);
            // Boundary runs counter-clockwise seen from along `normal`.
            normal.dot((b - a).cross(x - a)) >= -tolerance * (b - a).length()
        })
    };
    let mut faces = Vec::new();
    let mut area = 0.0;
    for (face, tri) in p.triangles().iter().enumerate() {
        let plane = p.face_planes()[face];
        if plane.normal.dot(normal) > -1.0 + 1e-9 {
            continue;
        }
        let v = tri.map(|i| p.vertices()[i as usize]);
        if v.iter()
            .any(|x| (normal.dot(*x) - offset).abs() > tolerance)
        {
            continue;
        }
        if !v.iter().all(|x| inside(*x)) {
            continue;
        }
        faces.push(face as u32);
        area += 0.5 * (v[1] - v[0]).cross(v[2] - v[0]).length();
    }
    if (area - mouth.area).abs() > MATCH_TOLERANCE * mouth.area {
        // Name a vertex of the child's face that no parent face reaches, when there is one.
        return Err(RegionError::ConnectionNotMatched {
            region: child as u32,
            parent: parent as u32,
            child_area: mouth.area,
            parent_area: area,
        });
    }
    for &i in &mouth.boundary_indices {
        let distance = normal.dot(c.vertices()[i as usize]) - offset;
        if distance.abs() > tolerance {
            return Err(RegionError::ConnectionNotPlanar {
                region: child as u32,
                parent: parent as u32,
                vertex: i,
                distance,
            });
        }
    }
    Ok((
        Connection {
            parent: parent as u32,
            child: child as u32,
            polygon: mouth.boundary.clone(),
            normal,
            area: mouth.area,
        },
        faces,
    ))
}

fn enclosing_sphere(regions: &[Region]) -> Sphere {
    let (lo, hi) = regions
        .iter()
        .flat_map(|r| r.cavity.vertices().iter())
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(*v), hi.max(*v))
        });
    let center = (lo + hi) * 0.5;
    let radius = regions
        .iter()
        .flat_map(|r| r.cavity.vertices().iter())
        .map(|v| v.distance(center))
        .fold(0.0, f64::max);
    Sphere { center, radius }
}
