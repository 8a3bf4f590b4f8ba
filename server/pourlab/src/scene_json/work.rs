//! What a scene costs to build, measured before it is built: the faces of its containers'
//! meshes, from the shapes' parameters. A world's build time grows with the faces it meshes
//! and chooses level models for, container by container (docs/api.md, "Scene builds"), so
//! their sum is the scene's work, and a scene over the server's budget is refused up front,
//! naming the field that makes it big. Owns the count and the refusal; must not build.

use glam::DVec3;
use liquid::geometry::concave_shapes::{box_regions, concavity_breaks};
use liquid::geometry::shapes::{MAX_PROFILE_POINTS, MAX_SEGMENTS};
use liquid::{BoxRegion, MAX_REGIONS};

use super::scene::SceneJson;
use super::shape::ShapeJson;

/// The default budget of a scene's work, in faces: the exact level kernel's face limit, so
/// that no region of a scene within it needs level tables and its build is the kernel's
/// preparation (a fraction of a second in a release build: a 16,384-face curved lathe in about
/// 0.2 s). A region over the limit sweeps tables, seconds to minutes: a server that wants such
/// scenes raises the budget. See docs/benchmarks.md, "Scene builds".
pub const DEFAULT_MAX_SCENE_FACES: usize = liquid::geometry::EXACT_FACE_LIMIT;

/// A scene whose faces are over the budget: `field` is the parameter of the container at
/// which the sum crosses it.
#[derive(Clone, Debug, PartialEq)]
pub struct OverBudget {
    pub field: String,
    pub faces: usize,
    pub limit: usize,
}

impl std::fmt::Display for OverBudget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: the scene's containers come to {} faces, over this server's budget of {} \
             faces a scene (--max-scene-faces): fewer segments, triangles or containers",
            self.field, self.faces, self.limit
        )
    }
}

impl std::error::Error for OverBudget {}

/// Refuses a scene whose containers' faces add up to more than `limit`.
pub fn check_work(scene: &SceneJson, limit: usize) -> Result<(), OverBudget> {
    let mut total = 0usize;
    let mut crossing = None;
    for (i, c) in scene.containers.iter().enumerate() {
        total = total.saturating_add(faces(&c.shape));
        if total > limit && crossing.is_none() {
            crossing = Some(format!(
                "containers[{i}].shape.{}",
                size_parameter(&c.shape)
            ));
        }
    }
    match crossing {
        Some(field) => Err(OverBudget {
            field,
            faces: total,
            limit,
        }),
        None => Ok(()),
    }
}

/// The faces of a shape's mesh (over all its regions), or a bound a little above it: what
/// the shape's parameters give, without building it. A box tree, at most 64 boxes, is
/// meshed to count them, since its faces are cut on the grid of all its contacts. Parameters
/// the model refuses before it meshes anything (segments or boxes out of range) count
/// nothing: the build names them with their own error.
pub fn faces(shape: &ShapeJson) -> usize {
    // Each step up a profile is two triangles per segment; each convex piece adds two caps.
    let lathe = |points: usize, pieces: usize, segments: u32| {
        if !(3..=MAX_SEGMENTS).contains(&segments) || points > MAX_PROFILE_POINTS {
            return 0;
        }
        2 * segments as usize * (points.saturating_sub(1) + pieces)
    };
    match shape {
        ShapeJson::Cylinder { segments, .. } | ShapeJson::Frustum { segments, .. } => {
            lathe(2, 1, *segments)
        }
        ShapeJson::Bowl {
            segments, rings, ..
        } => lathe(*rings as usize + 1, 1, *segments),
        ShapeJson::Lathe { profile, segments } => {
            let points: Vec<(f64, f64)> = profile.iter().map(|p| (p[0], p[1])).collect();
            lathe(
                profile.len(),
                concavity_breaks(&points).len() + 1,
                *segments,
            )
        }
        // A bulb of 9 profile points under a neck: two pieces.
        ShapeJson::VolumetricFlask { segments, .. } => lathe(10, 2, *segments),
        // Body, shoulder and neck: three pieces of one profile step each.
        ShapeJson::Bottle { segments, .. } => lathe(4, 3, *segments),
        // The flask, a neck cut around the side arm's opening, and the arm.
        ShapeJson::BranchedFlask { segments, .. } => {
            lathe(10, 2, *segments) + lathe(3, 2, *segments) + 64
        }
        ShapeJson::Box { .. } => 12,
        ShapeJson::UTube { .. } | ShapeJson::LVessel { .. } => 64,
        ShapeJson::Mesh { triangles, .. } => triangles.len(),
        ShapeJson::Regions { regions, .. } => regions.iter().map(|r| r.triangles.len()).sum(),
        ShapeJson::BoxTree { boxes, .. } if boxes.len() > MAX_REGIONS => 0,
        ShapeJson::BoxTree { boxes, mouth } => {
            let regions: Vec<BoxRegion> = boxes
                .iter()
                .map(|b| BoxRegion {
                    min: DVec3::from_array(b.min),
                    max: DVec3::from_array(b.max),
                    parent: b.parent,
                })
                .collect();
            let mouth = mouth.map(|[a, b]| ((a[0], a[1]), (b[0], b[1])));
            // A tree that does not build is refused by the build, after this count.
            box_regions(&regions, mouth).map_or(12 * boxes.len(), |tree| {
                tree.regions()
                    .iter()
                    .map(|r| r.cavity.triangles().len())
                    .sum()
            })
        }
    }
}

/// The parameter that makes a shape's faces many, under the shape's key: the one to name
/// when it is over budget (`cylinder.segments`).
fn size_parameter(shape: &ShapeJson) -> &'static str {
    match shape {
        ShapeJson::Cylinder { .. } => "cylinder.segments",
        ShapeJson::Frustum { .. } => "frustum.segments",
        ShapeJson::Bowl { .. } => "bowl.segments",
        ShapeJson::Lathe { .. } => "lathe.segments",
        ShapeJson::VolumetricFlask { .. } => "volumetric_flask.segments",
        ShapeJson::Bottle { .. } => "bottle.segments",
        ShapeJson::BranchedFlask { .. } => "branched_flask.segments",
        ShapeJson::Mesh { .. } => "mesh.triangles",
        ShapeJson::Regions { .. } => "regions.regions",
        ShapeJson::BoxTree { .. } => "box_tree.boxes",
        ShapeJson::Box { .. } => "box",
        ShapeJson::UTube { .. } => "u_tube",
        ShapeJson::LVessel { .. } => "l_vessel",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::json::from_json;

    fn shape(json: &str) -> ShapeJson {
        from_json(json.as_bytes()).unwrap()
    }

    /// The faces of the world a shape builds, over its regions.
    fn built_faces(shape: &ShapeJson) -> usize {
        let scene = liquid::Scene {
            containers: vec![liquid::ContainerSpec {
                id: "c".into(),
                movable: false,
                shape: shape.to_shape(),
                pose: liquid::Pose::IDENTITY,
                volume_ml: 0.0,
                gas_tight_walls: false,
            }],
            ..liquid::Scene::default()
        };
        let world = liquid::World::new(&scene).unwrap();
        let regions = world.containers()[0].regions().regions();
        regions.iter().map(|r| r.cavity.triangles().len()).sum()
    }

    #[test]
    fn the_count_is_the_built_faces_or_a_little_above() {
        let shapes = [
            r#"{"cylinder": {"radius": 0.04, "height": 0.1, "segments": 64}}"#,
            r#"{"frustum": {"bottom_radius": 0.03, "top_radius": 0.04, "height": 0.1, "segments": 48}}"#,
            r#"{"box": {"size": [0.1, 0.1, 0.1]}}"#,
            r#"{"bowl": {"radius": 0.1, "depth": 0.05, "segments": 32, "rings": 6}}"#,
            r#"{"lathe": {"profile": [[0.02, 0], [0.04, 0.03], [0.02, 0.06], [0.03, 0.1]], "segments": 24}}"#,
            r#"{"volumetric_flask": {"bulb_radius": 0.05, "neck_radius": 0.01, "neck_height": 0.05}}"#,
            r#"{"bottle": {"body_radius": 0.03, "body_height": 0.1, "shoulder_height": 0.02,
                "neck_radius": 0.01, "neck_height": 0.04}}"#,
            r#"{"branched_flask": {"bulb_radius": 0.05, "neck_radius": 0.012, "neck_height": 0.08,
                "arm_height": 0.04, "arm_width": 0.01, "arm_length": 0.05}}"#,
            r#"{"u_tube": {"width": 0.02, "height": 0.1, "gap": 0.03, "bottom_height": 0.02}}"#,
            r#"{"l_vessel": {"arm_width": 0.02, "height": 0.1, "foot_length": 0.05, "foot_height": 0.02}}"#,
            r#"{"box_tree": {"boxes": [{"min": [0, 0.05, 0], "max": [0.02, 0.1, 0.02]},
                {"min": [0, 0, 0], "max": [0.06, 0.05, 0.02], "parent": 0}]}}"#,
        ];
        for json in shapes {
            let shape = shape(json);
            let (counted, built) = (faces(&shape), built_faces(&shape));
            assert!(
                counted >= built && counted <= 2 * built.max(12),
                "{json}: counted {counted}, built {built}"
            );
        }
    }

    #[test]
    fn what_the_model_refuses_before_meshing_counts_nothing() {
        let huge =
            shape(r#"{"cylinder": {"radius": 0.04, "height": 0.1, "segments": 4000000000}}"#);
        assert_eq!(faces(&huge), 0);
        let boxes: Vec<String> = (0..=MAX_REGIONS)
            .map(|i| format!(r#"{{"min": [0, {i}, 0], "max": [1, {}, 1]}}"#, i + 1))
            .collect();
        let many = shape(&format!(
            r#"{{"box_tree": {{"boxes": [{}]}}}}"#,
            boxes.join(",")
        ));
        assert_eq!(faces(&many), 0);
    }

    #[test]
    fn a_scene_over_the_budget_names_the_container_that_crosses_it() {
        let cup = |segments: u32| {
            format!(
                r#"{{"id": "c{segments}", "shape": {{"cylinder": {{"radius": 0.04, "height": 0.1,
                    "segments": {segments}}}}}, "pose": {{"position": [0, 0, 0]}}}}"#
            )
        };
        let scene = |cups: &[u32]| -> SceneJson {
            let containers: Vec<String> = cups.iter().map(|&s| cup(s)).collect();
            from_json(format!(r#"{{"containers": [{}]}}"#, containers.join(",")).as_bytes())
                .unwrap()
        };
        // 4 faces a segment: 1,000 + 2,000 + 4,000 faces.
        let three = scene(&[250, 500, 1000]);
        assert_eq!(check_work(&three, 7000), Ok(()));
        let error = check_work(&three, 2999).unwrap_err();
        assert_eq!(error.field, "containers[1].shape.cylinder.segments");
        assert_eq!((error.faces, error.limit), (7000, 2999));
        assert!(
            error
                .to_string()
                .starts_with("containers[1].shape.cylinder.segments: the scene's containers"),
            "{error}"
        );
    }

    #[test]
    fn every_size_parameter_is_under_the_shapes_key() {
        for json in [
            r#"{"mesh": {"vertices": [], "triangles": [], "mouth": []}}"#,
            r#"{"regions": {"regions": []}}"#,
            r#"{"box_tree": {"boxes": []}}"#,
            r#"{"bottle": {"body_radius": 1, "body_height": 1, "shoulder_height": 1,
                "neck_radius": 1, "neck_height": 1}}"#,
        ] {
            let shape = shape(json);
            let key = shape.to_shape().key();
            assert!(size_parameter(&shape).starts_with(key), "{json}");
        }
    }
}
