//! A container's cavity as the scene file gives it (`ShapeJson`) and its conversion to
//! `liquid::Shape`, field for field. Must not check the numbers: the model checks each and
//! names it by the same path (`containers[0].shape.bottle.neck_radius`), since every key here
//! is the model's name for the shape and its parameters.

use glam::DVec3;
use liquid::{BoxRegion, RegionMesh, Shape};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// A container's cavity in its local frame: origin at the centre of the base, +y the axis,
/// the mouth at the top. Metres.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeJson {
    Cylinder {
        radius: f64,
        height: f64,
        segments: u32,
    },
    Frustum {
        bottom_radius: f64,
        top_radius: f64,
        height: f64,
        segments: u32,
    },
    Box {
        #[schema(min_items = 3, max_items = 3)]
        size: [f64; 3],
    },
    Bowl {
        radius: f64,
        depth: f64,
        segments: u32,
        rings: u32,
    },
    /// A solid of revolution: `[radius, height]` pairs from the base up.
    Lathe {
        profile: Vec<[f64; 2]>,
        #[serde(default = "lathe_segments")]
        segments: u32,
    },
    /// A closed convex triangle mesh with outward faces; `mouth` lists the open faces.
    Mesh {
        vertices: Vec<[f64; 3]>,
        triangles: Vec<[u32; 3]>,
        mouth: Vec<u32>,
    },
    /// A concave cavity given as its convex regions (section 4): one closed convex mesh per
    /// region, exactly one with `parent` null (the mouth region). `whole`, if given, is the
    /// whole cavity's closed mesh, whose volume the regions must add up to.
    Regions {
        regions: Vec<RegionJson>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        whole: Option<WholeJson>,
    },
    /// Axis-aligned boxes touching face to face, a tree (exactly one with `parent` null, the
    /// mouth region); `mouth` is an `[[x0, z0], [x1, z1]]` rectangle on that box's top face,
    /// the whole top face when absent.
    BoxTree {
        boxes: Vec<BoxJson>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        mouth: Option<[[f64; 2]; 2]>,
    },
    /// Bulb and neck: two regions.
    VolumetricFlask {
        bulb_radius: f64,
        neck_radius: f64,
        neck_height: f64,
        #[serde(default = "lathe_segments")]
        segments: u32,
    },
    /// Body, shoulder and neck: three regions.
    Bottle {
        body_radius: f64,
        body_height: f64,
        shoulder_height: f64,
        neck_radius: f64,
        neck_height: f64,
        #[serde(default = "lathe_segments")]
        segments: u32,
    },
    /// Two square arms `width` wide, inner walls `gap` apart, joined by a bottom
    /// `bottom_height` high; the left (-x) arm is open. Three regions.
    UTube {
        width: f64,
        height: f64,
        gap: f64,
        bottom_height: f64,
    },
    /// An upright open arm and a closed foot along +x: two regions.
    LVessel {
        arm_width: f64,
        height: f64,
        foot_length: f64,
        foot_height: f64,
    },
    /// A flask whose neck has a side arm `arm_height` above the bulb: three regions, a tree.
    BranchedFlask {
        bulb_radius: f64,
        neck_radius: f64,
        neck_height: f64,
        arm_height: f64,
        arm_width: f64,
        arm_length: f64,
        #[serde(default = "lathe_segments")]
        segments: u32,
    },
}

/// One region of a `regions` shape: a closed convex mesh with outward faces;
/// `parent_faces` are its faces on the connection to `parent` (for the mouth region, whose
/// `parent` is null, they are the mouth).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RegionJson {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
    pub parent_faces: Vec<u32>,
    #[serde(default)]
    pub parent: Option<u32>,
}

/// The whole cavity of a `regions` shape, to check the regions against.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct WholeJson {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

/// One box of a `box_tree` shape (local frame, metres).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct BoxJson {
    #[schema(min_items = 3, max_items = 3)]
    pub min: [f64; 3],
    #[schema(min_items = 3, max_items = 3)]
    pub max: [f64; 3],
    #[serde(default)]
    pub parent: Option<u32>,
}

/// Segments of a lathe when the file gives none: the model's default.
fn lathe_segments() -> u32 {
    liquid::DEFAULT_SEGMENTS
}

impl ShapeJson {
    /// The model's shape, field for field: the model checks every number.
    pub(super) fn to_shape(&self) -> Shape {
        let points =
            |vertices: &[[f64; 3]]| vertices.iter().copied().map(DVec3::from_array).collect();
        match self {
            ShapeJson::Cylinder {
                radius,
                height,
                segments,
            } => Shape::Cylinder {
                radius: *radius,
                height: *height,
                segments: *segments,
            },
            ShapeJson::Frustum {
                bottom_radius,
                top_radius,
                height,
                segments,
            } => Shape::Frustum {
                bottom_radius: *bottom_radius,
                top_radius: *top_radius,
                height: *height,
                segments: *segments,
            },
            ShapeJson::Box { size } => Shape::Box {
                size: DVec3::from_array(*size),
            },
            ShapeJson::Bowl {
                radius,
                depth,
                segments,
                rings,
            } => Shape::Bowl {
                radius: *radius,
                depth: *depth,
                segments: *segments,
                rings: *rings,
            },
            ShapeJson::Lathe { profile, segments } => Shape::Lathe {
                profile: profile.iter().map(|p| (p[0], p[1])).collect(),
                segments: *segments,
            },
            ShapeJson::Mesh {
                vertices,
                triangles,
                mouth,
            } => Shape::Mesh {
                vertices: points(vertices),
                triangles: triangles.clone(),
                mouth: mouth.clone(),
            },
            ShapeJson::Regions { regions, whole } => Shape::Regions {
                regions: regions
                    .iter()
                    .map(|r| RegionMesh {
                        vertices: points(&r.vertices),
                        triangles: r.triangles.clone(),
                        parent_faces: r.parent_faces.clone(),
                        parent: r.parent,
                    })
                    .collect(),
                whole: whole
                    .as_ref()
                    .map(|w| (points(&w.vertices), w.triangles.clone())),
            },
            ShapeJson::BoxTree { boxes, mouth } => Shape::BoxTree {
                boxes: boxes
                    .iter()
                    .map(|b| BoxRegion {
                        min: DVec3::from_array(b.min),
                        max: DVec3::from_array(b.max),
                        parent: b.parent,
                    })
                    .collect(),
                mouth: mouth.map(|[a, b]| ((a[0], a[1]), (b[0], b[1]))),
            },
            ShapeJson::VolumetricFlask {
                bulb_radius,
                neck_radius,
                neck_height,
                segments,
            } => Shape::VolumetricFlask {
                bulb_radius: *bulb_radius,
                neck_radius: *neck_radius,
                neck_height: *neck_height,
                segments: *segments,
            },
            ShapeJson::Bottle {
                body_radius,
                body_height,
                shoulder_height,
                neck_radius,
                neck_height,
                segments,
            } => Shape::Bottle {
                body_radius: *body_radius,
                body_height: *body_height,
                shoulder_height: *shoulder_height,
                neck_radius: *neck_radius,
                neck_height: *neck_height,
                segments: *segments,
            },
            ShapeJson::UTube {
                width,
                height,
                gap,
                bottom_height,
            } => Shape::UTube {
                width: *width,
                height: *height,
                gap: *gap,
                bottom_height: *bottom_height,
            },
            ShapeJson::LVessel {
                arm_width,
                height,
                foot_length,
                foot_height,
            } => Shape::LVessel {
                arm_width: *arm_width,
                height: *height,
                foot_length: *foot_length,
                foot_height: *foot_height,
            },
            ShapeJson::BranchedFlask {
                bulb_radius,
                neck_radius,
                neck_height,
                arm_height,
                arm_width,
                arm_length,
                segments,
            } => Shape::BranchedFlask {
                bulb_radius: *bulb_radius,
                neck_radius: *neck_radius,
                neck_height: *neck_height,
                arm_height: *arm_height,
                arm_width: *arm_width,
                arm_length: *arm_length,
                segments: *segments,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::json::from_json;

    /// The model's error paths use its shape names; they must be this file's keys.
    #[test]
    fn every_shape_key_is_the_models_name() {
        let shapes = [
            r#"{"cylinder": {"radius": 1, "height": 1, "segments": 3}}"#,
            r#"{"frustum": {"bottom_radius": 1, "top_radius": 1, "height": 1, "segments": 3}}"#,
            r#"{"box": {"size": [1, 1, 1]}}"#,
            r#"{"bowl": {"radius": 1, "depth": 1, "segments": 3, "rings": 1}}"#,
            r#"{"lathe": {"profile": []}}"#,
            r#"{"mesh": {"vertices": [], "triangles": [], "mouth": []}}"#,
            r#"{"regions": {"regions": []}}"#,
            r#"{"box_tree": {"boxes": []}}"#,
            r#"{"volumetric_flask": {"bulb_radius": 1, "neck_radius": 1, "neck_height": 1}}"#,
            r#"{"bottle": {"body_radius": 1, "body_height": 1, "shoulder_height": 1,
                "neck_radius": 1, "neck_height": 1}}"#,
            r#"{"u_tube": {"width": 1, "height": 1, "gap": 1, "bottom_height": 1}}"#,
            r#"{"l_vessel": {"arm_width": 1, "height": 1, "foot_length": 1, "foot_height": 1}}"#,
            r#"{"branched_flask": {"bulb_radius": 1, "neck_radius": 1, "neck_height": 1,
                "arm_height": 1, "arm_width": 1, "arm_length": 1}}"#,
        ];
        for json in shapes {
            let shape: ShapeJson = from_json(json.as_bytes()).unwrap();
            let value = serde_json::to_value(&shape).unwrap();
            let key = value.as_object().unwrap().keys().next().unwrap().clone();
            assert_eq!(key, shape.to_shape().key());
        }
    }
}
