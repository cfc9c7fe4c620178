//! Foxglove's well-known message schemas, JSON encoding: the messages a recording holds, typed.
//!
//! Each type serialises to exactly the JSON object its schema describes (every required field,
//! no other), so Foxglove and any JSON Schema validator read it. The schema texts are those of
//! the `@foxglove/schemas` 2.1.0 package (MIT), kept in `src/record/schemas/` with their
//! origin; [`SCHEMAS`] lists them for the MCAP `Schema` records.
//!
//! Units follow quadnav and Foxglove: metres, seconds, unit quaternions, colours in [0, 1].

use crate::math::{Quat, Vec3};
use serde::{Deserialize, Serialize};

/// A JSON Schema as written into an MCAP `Schema` record (encoding `jsonschema`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Schema {
    /// Schema name, e.g. `foxglove.SceneUpdate`.
    pub name: &'static str,
    /// The JSON Schema text.
    pub json: &'static str,
}

/// `foxglove.SceneUpdate`: entities to add or replace, and deletions.
pub const SCENE_UPDATE: Schema = Schema {
    name: "foxglove.SceneUpdate",
    json: include_str!("schemas/foxglove.SceneUpdate.json"),
};
/// `foxglove.FrameTransform`: the pose of a child frame in its parent frame.
pub const FRAME_TRANSFORM: Schema = Schema {
    name: "foxglove.FrameTransform",
    json: include_str!("schemas/foxglove.FrameTransform.json"),
};
/// `foxglove.Log`: a timestamped text message with a level.
pub const LOG: Schema = Schema {
    name: "foxglove.Log",
    json: include_str!("schemas/foxglove.Log.json"),
};
/// `foxglove.PointCloud`: packed points in a frame.
pub const POINT_CLOUD: Schema = Schema {
    name: "foxglove.PointCloud",
    json: include_str!("schemas/foxglove.PointCloud.json"),
};
/// quadnav's own per-step scalars (`quadnav.FlightState`), for plots.
pub const FLIGHT_STATE: Schema = Schema {
    name: "quadnav.FlightState",
    json: include_str!("schemas/quadnav.FlightState.json"),
};

/// Every schema a recording may use.
pub const SCHEMAS: [Schema; 5] = [
    SCENE_UPDATE,
    FRAME_TRANSFORM,
    LOG,
    POINT_CLOUD,
    FLIGHT_STATE,
];

/// A point in time (`time`: seconds and nanoseconds since the recording's epoch, t = 0 at the
/// flight's start).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: u32,
    /// Nanoseconds, 0 to 999 999 999.
    pub nsec: u32,
}

impl Time {
    /// The time `ns` nanoseconds after the epoch.
    pub fn from_nanos(ns: u64) -> Time {
        Time {
            sec: u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX),
            nsec: (ns % 1_000_000_000) as u32,
        }
    }

    /// Nanoseconds after the epoch.
    pub fn nanos(self) -> u64 {
        u64::from(self.sec) * 1_000_000_000 + u64::from(self.nsec)
    }
}

/// A length of time (`duration`); zero is "forever" for an entity's lifetime.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Duration {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds, 0 to 999 999 999.
    pub nsec: u32,
}

/// `foxglove.Vector3` (also `foxglove.Point3`, which has the same fields).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    /// x (m, or the vector's unit).
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

impl From<Vec3> for Vector3 {
    fn from(v: Vec3) -> Self {
        Vector3 {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

impl From<Vector3> for Vec3 {
    fn from(v: Vector3) -> Self {
        Vec3::new(v.x, v.y, v.z)
    }
}

/// `foxglove.Quaternion` (x, y, z, w).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w (the scalar part).
    pub w: f64,
}

impl Quaternion {
    /// The identity rotation.
    pub const IDENTITY: Quaternion = Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };
}

impl From<Quat> for Quaternion {
    fn from(q: Quat) -> Self {
        Quaternion {
            x: q.x,
            y: q.y,
            z: q.z,
            w: q.w,
        }
    }
}

impl From<Quaternion> for Quat {
    fn from(q: Quaternion) -> Self {
        Quat::from_xyzw(q.x, q.y, q.z, q.w)
    }
}

/// `foxglove.Pose`: a position and an orientation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position (m).
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

impl Pose {
    /// A pose at `position` with orientation `q`.
    pub fn new(position: Vec3, q: Quat) -> Pose {
        Pose {
            position: position.into(),
            orientation: q.into(),
        }
    }

    /// An unrotated pose at `position`.
    pub fn at(position: Vec3) -> Pose {
        Pose {
            position: position.into(),
            orientation: Quaternion::IDENTITY,
        }
    }
}

/// `foxglove.Color`: red, green, blue and alpha, each in [0, 1].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Alpha (1 is opaque).
    pub a: f64,
}

impl Color {
    /// The colour of 8-bit `rgb` with alpha `a`.
    pub fn rgb8((r, g, b): (u8, u8, u8), a: f64) -> Color {
        Color {
            r: f64::from(r) / 255.0,
            g: f64::from(g) / 255.0,
            b: f64::from(b) / 255.0,
            a,
        }
    }
}

/// `foxglove.KeyValuePair`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct KeyValuePair {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}

/// `foxglove.ArrowPrimitive`: an arrow from the pose's position along the pose's +x axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArrowPrimitive {
    /// Tail position; identity orientation points along +x.
    pub pose: Pose,
    /// Shaft length (m).
    pub shaft_length: f64,
    /// Shaft diameter (m).
    pub shaft_diameter: f64,
    /// Head length (m).
    pub head_length: f64,
    /// Head diameter (m).
    pub head_diameter: f64,
    /// Colour.
    pub color: Color,
}

/// `foxglove.CubePrimitive`: a box centred at the pose.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CubePrimitive {
    /// Centre and orientation.
    pub pose: Pose,
    /// Full size along the box's x, y, z (m).
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// `foxglove.SpherePrimitive`: an ellipsoid centred at the pose.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpherePrimitive {
    /// Centre and orientation.
    pub pose: Pose,
    /// Diameters along x, y, z (m).
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// `foxglove.CylinderPrimitive`: a cylinder (or cone) along the pose's z axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CylinderPrimitive {
    /// Centre (middle of the axis) and orientation.
    pub pose: Pose,
    /// Diameters along x and y, height along z (m).
    pub size: Vector3,
    /// Scale of the bottom face (1 for a cylinder).
    pub bottom_scale: f64,
    /// Scale of the top face (1 for a cylinder).
    pub top_scale: f64,
    /// Colour.
    pub color: Color,
}

/// `foxglove.LineType`: `LINE_STRIP` (0), `LINE_LOOP` (1), `LINE_LIST` (2).
pub const LINE_STRIP: u8 = 0;

/// `foxglove.LinePrimitive`: a polyline.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinePrimitive {
    /// `foxglove.LineType` ([`LINE_STRIP`] for paths).
    #[serde(rename = "type")]
    pub kind: u8,
    /// Origin of the points.
    pub pose: Pose,
    /// Width (m, or px when `scale_invariant`).
    pub thickness: f64,
    /// Whether `thickness` is in pixels.
    pub scale_invariant: bool,
    /// Points (m), in the pose's frame.
    pub points: Vec<Vector3>,
    /// Colour of the whole line (when `colors` is empty).
    pub color: Color,
    /// Per-point colours (empty: `color`).
    pub colors: Vec<Color>,
    /// Indices into `points` (empty: all points in order).
    pub indices: Vec<u32>,
}

/// `foxglove.TextPrimitive`: a text label.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TextPrimitive {
    /// Centre of the text.
    pub pose: Pose,
    /// Whether the text always faces the camera.
    pub billboard: bool,
    /// Font size (px when `scale_invariant`, else m).
    pub font_size: f64,
    /// Whether `font_size` is in pixels.
    pub scale_invariant: bool,
    /// Colour.
    pub color: Color,
    /// The text.
    pub text: String,
}

/// `foxglove.SceneEntity`: a set of primitives in one frame, added or replaced by its `id`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneEntity {
    /// Time the entity applies from.
    pub timestamp: Time,
    /// Frame the primitives are given in.
    pub frame_id: String,
    /// Identifier: an entity replaces the earlier one of the same id on the same topic.
    pub id: String,
    /// How long the entity lasts; zero is until replaced or deleted.
    pub lifetime: Duration,
    /// Whether the entity moves with its frame (true) or stays where the frame was at
    /// `timestamp` (false).
    pub frame_locked: bool,
    /// Free key–value facts shown with the entity.
    pub metadata: Vec<KeyValuePair>,
    /// Arrows.
    pub arrows: Vec<ArrowPrimitive>,
    /// Boxes.
    pub cubes: Vec<CubePrimitive>,
    /// Spheres.
    pub spheres: Vec<SpherePrimitive>,
    /// Cylinders.
    pub cylinders: Vec<CylinderPrimitive>,
    /// Lines.
    pub lines: Vec<LinePrimitive>,
    /// Triangle lists (`foxglove.TriangleListPrimitive`: quadnav writes mesh obstacles so).
    pub triangles: Vec<serde_json::Value>,
    /// Text labels.
    pub texts: Vec<TextPrimitive>,
    /// Meshes (quadnav writes none yet).
    pub models: Vec<serde_json::Value>,
}

impl SceneEntity {
    /// An empty entity `id` in `frame_id` at `timestamp`, lasting until replaced.
    pub fn new(timestamp: Time, frame_id: impl Into<String>, id: impl Into<String>) -> Self {
        SceneEntity {
            timestamp,
            frame_id: frame_id.into(),
            id: id.into(),
            lifetime: Duration::default(),
            frame_locked: false,
            metadata: Vec::new(),
            arrows: Vec::new(),
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: Vec::new(),
            texts: Vec::new(),
            models: Vec::new(),
        }
    }

    /// Adds a metadata pair.
    pub fn meta(mut self, key: &str, value: impl Into<String>) -> Self {
        self.metadata.push(KeyValuePair {
            key: key.into(),
            value: value.into(),
        });
        self
    }
}

/// `foxglove.SceneEntityDeletionType`: delete the entity of one id.
pub const DELETE_MATCHING_ID: u8 = 0;

/// `foxglove.SceneEntityDeletion`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneEntityDeletion {
    /// Entities added before this time are deleted.
    pub timestamp: Time,
    /// [`DELETE_MATCHING_ID`] (0) or all (1).
    #[serde(rename = "type")]
    pub kind: u8,
    /// The id, for [`DELETE_MATCHING_ID`].
    pub id: String,
}

/// `foxglove.SceneUpdate`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneUpdate {
    /// Deletions, applied before the entities.
    pub deletions: Vec<SceneEntityDeletion>,
    /// Entities to add or replace.
    pub entities: Vec<SceneEntity>,
}

/// `foxglove.FrameTransform`: the pose of `child_frame_id` in `parent_frame_id`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameTransform {
    /// Time of the transform.
    pub timestamp: Time,
    /// Parent frame (`world`).
    pub parent_frame_id: String,
    /// Child frame (e.g. `vrf/body`).
    pub child_frame_id: String,
    /// Child origin in the parent frame (m).
    pub translation: Vector3,
    /// Rotation child → parent.
    pub rotation: Quaternion,
}

/// `foxglove.LogLevel` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum LogLevel {
    /// INFO (2).
    Info = 2,
    /// WARNING (3).
    Warning = 3,
    /// ERROR (4).
    Error = 4,
}

/// `foxglove.Log`: a timestamped text message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Log {
    /// Time of the event.
    pub timestamp: Time,
    /// `foxglove.LogLevel` (2 INFO, 3 WARNING, 4 ERROR).
    pub level: u8,
    /// The message.
    pub message: String,
    /// Who logged it (the vehicle).
    pub name: String,
    /// Source file (empty).
    pub file: String,
    /// Source line (0).
    pub line: u32,
}

/// `foxglove.NumericType` of a 64-bit float.
pub const FLOAT64: u8 = 8;

/// `foxglove.PackedElementField`: one field of each packed point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PackedElementField {
    /// Field name (`x`, `y`, `z`, …).
    pub name: String,
    /// Byte offset in the point.
    pub offset: u32,
    /// `foxglove.NumericType` (e.g. [`FLOAT64`]).
    #[serde(rename = "type")]
    pub kind: u8,
}

/// `foxglove.PointCloud`: points packed `point_stride` bytes apart in `data` (base64 in JSON).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointCloud {
    /// Time the points were sensed.
    pub timestamp: Time,
    /// Frame of the points.
    pub frame_id: String,
    /// Origin of the points in that frame.
    pub pose: Pose,
    /// Bytes per point.
    pub point_stride: u32,
    /// Fields of each point.
    pub fields: Vec<PackedElementField>,
    /// The packed points, base64.
    pub data: String,
}

impl PointCloud {
    /// Points `points` (m) in `frame_id` at `timestamp`, packed as little-endian f64 x, y, z.
    pub fn xyz(timestamp: Time, frame_id: impl Into<String>, points: &[Vec3]) -> PointCloud {
        let mut bytes = Vec::with_capacity(points.len() * 24);
        for p in points {
            for c in [p.x, p.y, p.z] {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        let fields = ["x", "y", "z"]
            .iter()
            .zip([0u32, 8, 16])
            .map(|(n, offset)| PackedElementField {
                name: (*n).into(),
                offset,
                kind: FLOAT64,
            })
            .collect();
        PointCloud {
            timestamp,
            frame_id: frame_id.into(),
            pose: Pose::at(Vec3::ZERO),
            point_stride: 24,
            fields,
            data: base64(&bytes),
        }
    }
}

/// `quadnav.FlightState`: the per-step scalars of one vehicle, for plots. Values that are not
/// finite (η_min with no obstacle in range, h(z) without a D_s, the barrier without the filter)
/// are `null`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FlightState {
    /// Time of the control step.
    pub timestamp: Time,
    /// Time (s) since the start.
    pub t: f64,
    /// η_min (m): body box to the nearest obstacle; ≤ 0 is a contact.
    pub eta_min: Option<f64>,
    /// h(z) of eq. (5.14) (m²).
    pub cbf_h: Option<f64>,
    /// Applied thrust T (N).
    pub thrust: f64,
    /// Tracking error ‖r_r − r‖ (m).
    pub tracking_error: f64,
    /// Speed ‖ṙ‖ (m/s).
    pub speed: f64,
    /// ‖f_r‖, the virtual repulsive force (N).
    pub repulsive_force: f64,
    /// ‖f_e‖, the real external force (N).
    pub external_force: f64,
    /// ‖m (a − a_nom)‖, the safety filter's correction (N).
    pub filter_correction: f64,
    /// Height of the body's lowest point above the ground (m).
    pub ground_clearance: f64,
    /// The body touches an obstacle (η_min ≤ 0).
    pub contact: bool,
    /// The safety filter changed the command.
    pub cbf_active: bool,
    /// The filter's QP had no solution within the actuation limits.
    pub cbf_infeasible: bool,
    /// The filter's fallback commanded.
    pub cbf_fallback: bool,
    /// Smallest barrier value of the step (m).
    pub cbf_min_barrier: Option<f64>,
}

/// Standard base64 (RFC 4648, with padding), as JSON carries `bytes` fields.
pub fn base64(bytes: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            if k <= c.len() {
                s.push(ABC[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_rfc_4648_test_vectors() {
        for (plain, coded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(plain.as_bytes()), coded, "{plain}");
        }
    }

    #[test]
    fn every_schema_is_json_naming_itself() {
        for s in SCHEMAS {
            let v: serde_json::Value = serde_json::from_str(s.json).expect(s.name);
            assert_eq!(v["title"], s.name);
        }
    }

    /// The required fields of `schema` at JSON pointer `at` equal the keys `value` serialises.
    fn same_fields(schema: &serde_json::Value, at: &str, value: &serde_json::Value) {
        let node = schema.pointer(at).unwrap_or_else(|| panic!("{at}"));
        let mut required: Vec<&str> = node["required"]
            .as_array()
            .expect("required")
            .iter()
            .map(|v| v.as_str().expect("name"))
            .collect();
        let mut keys: Vec<&str> = value
            .as_object()
            .expect("object")
            .keys()
            .map(String::as_str)
            .collect();
        required.sort_unstable();
        keys.sort_unstable();
        assert_eq!(keys, required, "{at}");
    }

    #[test]
    fn the_types_write_exactly_the_required_fields_of_their_schemas() {
        let t = Time::from_nanos(1_500_000_000);
        let mut e = SceneEntity::new(t, "world", "a").meta("k", "v");
        let pose = Pose::at(Vec3::new(1.0, 2.0, 3.0));
        let color = Color::rgb8((10, 20, 30), 1.0);
        e.arrows.push(ArrowPrimitive {
            pose,
            shaft_length: 1.0,
            shaft_diameter: 0.1,
            head_length: 0.2,
            head_diameter: 0.2,
            color,
        });
        e.cylinders.push(CylinderPrimitive {
            pose,
            size: Vec3::ONE.into(),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color,
        });
        e.lines.push(LinePrimitive {
            kind: LINE_STRIP,
            pose,
            thickness: 1.0,
            scale_invariant: true,
            points: vec![Vec3::ZERO.into()],
            color,
            colors: Vec::new(),
            indices: Vec::new(),
        });
        let su: serde_json::Value = serde_json::from_str(SCENE_UPDATE.json).unwrap();
        let ent = "/properties/entities/items";
        let v = serde_json::to_value(&e).unwrap();
        same_fields(&su, ent, &v);
        same_fields(
            &su,
            &format!("{ent}/properties/arrows/items"),
            &v["arrows"][0],
        );
        same_fields(
            &su,
            &format!("{ent}/properties/cylinders/items"),
            &v["cylinders"][0],
        );
        same_fields(
            &su,
            &format!("{ent}/properties/lines/items"),
            &v["lines"][0],
        );
        let tf = FrameTransform {
            timestamp: t,
            parent_frame_id: "world".into(),
            child_frame_id: "b".into(),
            translation: Vec3::ZERO.into(),
            rotation: Quaternion::IDENTITY,
        };
        let ft: serde_json::Value = serde_json::from_str(FRAME_TRANSFORM.json).unwrap();
        same_fields(&ft, "", &serde_json::to_value(&tf).unwrap());
        let pc = PointCloud::xyz(t, "world", &[Vec3::new(1.0, 2.0, 3.0)]);
        let pcs: serde_json::Value = serde_json::from_str(POINT_CLOUD.json).unwrap();
        same_fields(&pcs, "", &serde_json::to_value(&pc).unwrap());
        assert_eq!(pc.data.len(), 32, "24 bytes in base64");
    }

    #[test]
    fn time_splits_nanoseconds() {
        let t = Time::from_nanos(5_005_000_000);
        assert_eq!((t.sec, t.nsec), (5, 5_000_000));
        assert_eq!(t.nanos(), 5_005_000_000);
    }
}
