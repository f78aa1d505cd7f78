//! A [`Recording`] as MCAP (SPEC §16): JSON messages with Foxglove's well-known schemas, so
//! that Foxglove's 3D panel shows the platform and its plots show the signals with no
//! layout of ours.
//!
//! Topics, each message stamped (log and publish time) with its row's `t`:
//! - `/platform/pose`: `foxglove.FrameTransform` from `base` to `platform` per row;
//! - `/reference/pose`: `foxglove.FrameTransform` from `base` to `reference` (the ghost);
//! - `/platform/legs`: `foxglove.SceneUpdate` per row, the six legs in frame `base`, each
//!   coloured by its force;
//! - `/platform/bodies`: `foxglove.SceneUpdate` once, the outlines of the base (frame `base`),
//!   the platform (frame `platform`) and the reference ghost (frame `reference`), locked to
//!   their frames;
//! - `/signals/<group>`: one JSON message per row holding the group's log columns, its
//!   schema naming each column's unit;
//! - `/events`: `foxglove.Log` at the stop of a partial run;
//! - `/config`: the run's `config.toml` once (also attached to the file as `config.toml`).
//!
//! Chunks are zstd-compressed on one thread, and the file holds no wall-clock time: the same
//! run gives the same bytes.

use crate::scene::{force_colour, outline, platform_ends_in_base, transform};
use crate::{RecordError, Recording};
use mcap::records::MessageHeader;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

/// The writer's library string in the MCAP header.
const LIBRARY: &str = concat!("stewart ", env!("CARGO_PKG_VERSION"));

/// Line thickness of a leg in Foxglove's 3D panel, m.
const LEG_THICKNESS: f64 = 0.006;

/// Line thickness of an outline, m.
const OUTLINE_THICKNESS: f64 = 0.004;

/// A time in ns from seconds (t ≥ 0, checked when the recording was read).
fn nanos(t: f64) -> u64 {
    (t * 1e9).round() as u64
}

/// Foxglove's `time` (sec, nsec) of a time in s.
fn stamp(t: f64) -> Value {
    let ns = nanos(t);
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn vec3(p: [f64; 3]) -> Value {
    json!({"x": p[0], "y": p[1], "z": p[2]})
}

fn colour(rgba: [u8; 4], alpha: f64) -> Value {
    let c = |k: usize| f64::from(rgba[k]) / 255.0;
    json!({"r": c(0), "g": c(1), "b": c(2), "a": alpha})
}

/// The identity pose of a primitive (its points are in the entity's frame).
fn identity() -> Value {
    json!({"position": vec3([0.0; 3]), "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}})
}

/// A `foxglove.LinePrimitive` through `points` (type 0: a strip).
fn line(points: &[[f64; 3]], rgba: [u8; 4], alpha: f64, thickness: f64) -> Value {
    json!({
        "type": 0,
        "pose": identity(),
        "thickness": thickness,
        "scale_invariant": false,
        "points": points.iter().map(|p| vec3(*p)).collect::<Vec<_>>(),
        "color": colour(rgba, alpha),
        "colors": [],
        "indices": [],
    })
}

/// A `foxglove.SceneEntity` of lines in `frame`.
fn entity(t: f64, frame: &str, id: &str, locked: bool, lines: Vec<Value>) -> Value {
    json!({
        "timestamp": stamp(t),
        "frame_id": frame,
        "id": id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": locked,
        "metadata": [],
        "arrows": [], "cubes": [], "spheres": [], "cylinders": [],
        "lines": lines,
        "triangles": [], "texts": [], "models": [],
    })
}

fn frame_transform(t: f64, child: &str, q: &[f64; 6]) -> Value {
    let (p, r) = transform(q);
    json!({
        "timestamp": stamp(t),
        "parent_frame_id": "base",
        "child_frame_id": child,
        "translation": vec3(p),
        "rotation": {"x": r[0], "y": r[1], "z": r[2], "w": r[3]},
    })
}

/// JSON Schema of Foxglove's `time`.
fn time_schema() -> Value {
    json!({"type": "object", "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}})
}

fn vector3_schema() -> Value {
    json!({"type": "object", "properties": {
        "x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}})
}

fn quaternion_schema() -> Value {
    json!({"type": "object", "properties": {
        "x": {"type": "number"}, "y": {"type": "number"},
        "z": {"type": "number"}, "w": {"type": "number"}}})
}

/// `foxglove.FrameTransform` as a JSON Schema.
fn frame_transform_schema() -> Value {
    json!({
        "title": "foxglove.FrameTransform",
        "description": "A transform between two reference frames in 3D space",
        "type": "object",
        "properties": {
            "timestamp": time_schema(),
            "parent_frame_id": {"type": "string"},
            "child_frame_id": {"type": "string"},
            "translation": vector3_schema(),
            "rotation": quaternion_schema(),
        }
    })
}

/// `foxglove.SceneUpdate` as a JSON Schema, its entities' primitive lists included (this
/// recording fills `lines` only).
fn scene_update_schema() -> Value {
    let colour = json!({"type": "object", "properties": {
        "r": {"type": "number"}, "g": {"type": "number"},
        "b": {"type": "number"}, "a": {"type": "number"}}});
    let pose = json!({"type": "object", "properties": {
        "position": vector3_schema(), "orientation": quaternion_schema()}});
    let line = json!({"type": "object", "properties": {
        "type": {"type": "integer", "description": "0 LINE_STRIP, 1 LINE_LOOP, 2 LINE_LIST"},
        "pose": pose,
        "thickness": {"type": "number"},
        "scale_invariant": {"type": "boolean"},
        "points": {"type": "array", "items": vector3_schema()},
        "color": colour,
        "colors": {"type": "array", "items": colour},
        "indices": {"type": "array", "items": {"type": "integer", "minimum": 0}}}});
    let any = json!({"type": "array", "items": {"type": "object"}});
    let entity = json!({"type": "object", "properties": {
        "timestamp": time_schema(),
        "frame_id": {"type": "string"},
        "id": {"type": "string"},
        "lifetime": {"type": "object", "properties": {
            "sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
        "frame_locked": {"type": "boolean"},
        "metadata": {"type": "array", "items": {"type": "object", "properties": {
            "key": {"type": "string"}, "value": {"type": "string"}}}},
        "arrows": any, "cubes": any, "spheres": any, "cylinders": any,
        "lines": {"type": "array", "items": line},
        "triangles": any, "texts": any, "models": any}});
    json!({
        "title": "foxglove.SceneUpdate",
        "description": "An update to the entities displayed in a 3D scene",
        "type": "object",
        "properties": {
            "deletions": {"type": "array", "items": {"type": "object"}},
            "entities": {"type": "array", "items": entity},
        }
    })
}

/// `foxglove.Log` as a JSON Schema.
fn log_schema() -> Value {
    json!({
        "title": "foxglove.Log",
        "description": "A log message",
        "type": "object",
        "properties": {
            "timestamp": time_schema(),
            "level": {"type": "integer", "description": "0 UNKNOWN, 1 DEBUG, 2 INFO, 3 WARNING, 4 ERROR, 5 FATAL"},
            "message": {"type": "string"},
            "name": {"type": "string"},
            "file": {"type": "string"},
            "line": {"type": "integer", "minimum": 0},
        }
    })
}

/// The schema of a signal group's messages: `t` and its log columns with their units.
fn group_schema(group: &crate::SignalGroup) -> Value {
    let mut props = serde_json::Map::new();
    props.insert("timestamp".into(), time_schema());
    props.insert(
        "t".into(),
        json!({"type": "number", "description": "time, s"}),
    );
    for c in &group.channels {
        let unit = if c.unit.is_empty() {
            "dimensionless".to_string()
        } else {
            c.unit.clone()
        };
        props.insert(
            c.column.clone(),
            json!({"type": "number", "description": format!("{} {}, {unit}", group.description, c.name)}),
        );
    }
    json!({
        "title": format!("stewart.signals.{}", group.name),
        "description": group.description,
        "type": "object",
        "properties": props,
    })
}

/// The MCAP file being written: its channels by topic and each one's next sequence number.
struct Out<W: Write + Seek> {
    writer: mcap::Writer<W>,
    channels: BTreeMap<String, (u16, u32)>,
}

impl<W: Write + Seek> Out<W> {
    fn channel(&mut self, topic: &str, schema: &Value, unit_note: &str) -> Result<(), RecordError> {
        let name = schema["title"].as_str().unwrap_or(topic).to_string();
        let data = serde_json::to_vec(schema).map_err(|e| RecordError(e.to_string()))?;
        let schema_id = self
            .writer
            .add_schema(&name, "jsonschema", &data)
            .map_err(mcap_error)?;
        let mut metadata = BTreeMap::new();
        if !unit_note.is_empty() {
            metadata.insert("units".to_string(), unit_note.to_string());
        }
        let id = self
            .writer
            .add_channel(schema_id, topic, "json", &metadata)
            .map_err(mcap_error)?;
        self.channels.insert(topic.to_string(), (id, 0));
        Ok(())
    }

    fn send(&mut self, topic: &str, t: f64, message: &Value) -> Result<(), RecordError> {
        let (id, seq) = self
            .channels
            .get_mut(topic)
            .expect("every topic gets its channel before its messages");
        let header = MessageHeader {
            channel_id: *id,
            sequence: *seq,
            log_time: nanos(t),
            publish_time: nanos(t),
        };
        *seq += 1;
        let data = serde_json::to_vec(message).map_err(|e| RecordError(e.to_string()))?;
        self.writer
            .write_to_known_channel(&header, &data)
            .map_err(mcap_error)
    }
}

fn mcap_error(e: mcap::McapError) -> RecordError {
    RecordError(format!("writing MCAP: {e}"))
}

/// The colour of the outlines and the ghost.
const BODY: [u8; 4] = [31, 94, 160, 255];
const BASE: [u8; 4] = [90, 90, 98, 255];
const GHOST: [u8; 4] = [235, 235, 235, 255];

/// Writes `rec` as MCAP to `out` (see the module docs).
///
/// The file is written beside `out` under a temporary name and renamed over `out` when
/// complete, so an error midway leaves no torn recording (and an earlier one stays).
pub fn write_mcap(rec: &Recording, out: &Path) -> Result<(), RecordError> {
    let tmp = crate::partial_path(out);
    let result = write_file(rec, &tmp).and_then(|()| {
        std::fs::rename(&tmp, out).map_err(|e| RecordError(format!("{}: {e}", out.display())))
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

fn write_file(rec: &Recording, out: &Path) -> Result<(), RecordError> {
    let file =
        std::fs::File::create(out).map_err(|e| RecordError(format!("{}: {e}", out.display())))?;
    let writer = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_threads(0)
        .profile("")
        .library(LIBRARY)
        .create(BufWriter::new(file))
        .map_err(mcap_error)?;
    let mut mc = Out {
        writer,
        channels: BTreeMap::new(),
    };
    write_into(rec, &mut mc)?;
    mc.writer.finish().map_err(mcap_error)?;
    let mut inner = mc.writer.into_inner();
    inner
        .flush()
        .map_err(|e| RecordError(format!("{}: {e}", out.display())))?;
    inner
        .get_ref()
        .sync_all()
        .map_err(|e| RecordError(format!("{}: {e}", out.display())))
}

fn write_into<W: Write + Seek>(rec: &Recording, mc: &mut Out<W>) -> Result<(), RecordError> {
    let t0 = rec.t[0];
    mc.channel("/platform/pose", &frame_transform_schema(), "m")?;
    mc.channel("/reference/pose", &frame_transform_schema(), "m")?;
    mc.channel("/platform/legs", &scene_update_schema(), "m")?;
    mc.channel("/platform/bodies", &scene_update_schema(), "m")?;
    for g in &rec.groups {
        mc.channel(&format!("/signals/{}", g.name), &group_schema(g), "")?;
    }
    let config_schema = json!({"title": "stewart.Config", "type": "object", "properties": {
        "timestamp": time_schema(), "name": {"type": "string"}, "text": {"type": "string"}}});
    mc.channel("/config", &config_schema, "")?;
    if rec.stop.is_some() {
        mc.channel("/events", &log_schema(), "")?;
    }

    // The run's description and its config, once.
    let mut info = BTreeMap::new();
    info.insert("name".to_string(), rec.name.clone());
    info.insert("rows".to_string(), rec.len().to_string());
    info.insert("every".to_string(), rec.every.to_string());
    info.insert("leg_force".to_string(), rec.leg_force_column.to_string());
    info.insert("force_range_n".to_string(), rec.force_range.to_string());
    if let Some(stop) = &rec.stop {
        info.insert("stopped".to_string(), stop.reason.clone());
    }
    mc.writer
        .write_metadata(&mcap::records::Metadata {
            name: "stewart.run".into(),
            metadata: info,
        })
        .map_err(mcap_error)?;
    if let Some(lat) = &rec.latency {
        let metrics = lat
            .metrics
            .iter()
            .map(|(k, v)| (k.clone(), v.to_string()))
            .collect();
        mc.writer
            .write_metadata(&mcap::records::Metadata {
                name: "stewart.latency".into(),
                metadata: metrics,
            })
            .map_err(mcap_error)?;
    }
    mc.writer
        .attach(&mcap::Attachment {
            log_time: nanos(t0),
            create_time: 0,
            name: "config.toml".into(),
            media_type: "application/toml".into(),
            data: std::borrow::Cow::Borrowed(rec.config.as_bytes()),
        })
        .map_err(mcap_error)?;
    mc.send(
        "/config",
        t0,
        &json!({"timestamp": stamp(t0), "name": "config.toml", "text": rec.config}),
    )?;
    let bodies = json!({"deletions": [], "entities": [
        entity(t0, "base", "base", true, vec![line(&outline(&rec.base_anchors), BASE, 1.0, OUTLINE_THICKNESS)]),
        entity(t0, "platform", "platform", true, vec![line(&outline(&rec.platform_anchors), BODY, 1.0, OUTLINE_THICKNESS)]),
        entity(t0, "reference", "reference", true, vec![line(&outline(&rec.platform_anchors), GHOST, 0.35, OUTLINE_THICKNESS)]),
    ]});
    mc.send("/platform/bodies", t0, &bodies)?;

    for k in 0..rec.len() {
        let t = rec.t[k];
        let q = &rec.pose[k];
        mc.send("/platform/pose", t, &frame_transform(t, "platform", q))?;
        mc.send(
            "/reference/pose",
            t,
            &frame_transform(t, "reference", &rec.reference[k]),
        )?;
        let tips = platform_ends_in_base(q, &rec.platform_anchors);
        let legs = (0..6)
            .map(|i| {
                let rgba = force_colour(rec.leg_force[k][i], rec.force_range);
                line(&[rec.base_anchors[i], tips[i]], rgba, 1.0, LEG_THICKNESS)
            })
            .collect();
        mc.send(
            "/platform/legs",
            t,
            &json!({"deletions": [], "entities": [entity(t, "base", "legs", false, legs)]}),
        )?;
        for g in &rec.groups {
            let n = g.channels.len();
            let mut m = serde_json::Map::new();
            m.insert("timestamp".into(), stamp(t));
            m.insert("t".into(), json!(t));
            for (c, v) in g.channels.iter().zip(&g.values[k * n..(k + 1) * n]) {
                m.insert(c.column.clone(), json!(v));
            }
            mc.send(&format!("/signals/{}", g.name), t, &Value::Object(m))?;
        }
    }
    if let Some(stop) = &rec.stop {
        mc.send(
            "/events",
            stop.t,
            &json!({"timestamp": stamp(stop.t), "level": 4, "message": format!("run stopped: {}", stop.reason),
                    "name": "stewart", "file": "PARTIAL", "line": 0}),
        )?;
    }
    Ok(())
}
