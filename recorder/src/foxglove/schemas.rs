//! JSON schemas of the Foxglove well-known message types the views use. Foxglove recognises
//! a channel by its schema *name* (`foxglove.Grid`, ...); the schema text documents the
//! fields for other readers. Times are `{sec, nsec}`, `bytes` fields base64 strings.

use serde_json::{json, Value};

fn time() -> Value {
    json!({"type": "object", "title": "time", "properties": {
        "sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}})
}

fn xyz(title: &str) -> Value {
    json!({"type": "object", "title": title, "properties": {
        "x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}})
}

fn pose() -> Value {
    json!({"type": "object", "title": "foxglove.Pose", "properties": {
        "position": xyz("foxglove.Vector3"),
        "orientation": {"type": "object", "title": "foxglove.Quaternion", "properties": {
            "x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}}}})
}

fn color() -> Value {
    json!({"type": "object", "title": "foxglove.Color", "properties": {
        "r": {"type": "number"}, "g": {"type": "number"}, "b": {"type": "number"}, "a": {"type": "number"}}})
}

fn object(title: &str, properties: Value) -> String {
    json!({"title": title, "type": "object", "properties": properties}).to_string()
}

/// `foxglove.LocationFix`: a GNSS position (a map panel shows it).
pub fn location_fix() -> String {
    object(
        "foxglove.LocationFix",
        json!({
            "timestamp": time(), "frame_id": {"type": "string"},
            "latitude": {"type": "number"}, "longitude": {"type": "number"}, "altitude": {"type": "number"},
            "position_covariance": {"type": "array", "items": {"type": "number"}, "minItems": 9, "maxItems": 9},
            "position_covariance_type": {"type": "integer", "oneOf": [
                {"title": "UNKNOWN", "const": 0}, {"title": "APPROXIMATED", "const": 1},
                {"title": "DIAGONAL_KNOWN", "const": 2}, {"title": "KNOWN", "const": 3}]},
        }),
    )
}

/// `foxglove.PoseInFrame`: a pose in a named frame.
pub fn pose_in_frame() -> String {
    object("foxglove.PoseInFrame", json!({"timestamp": time(), "frame_id": {"type": "string"}, "pose": pose()}))
}

/// `foxglove.FrameTransform`: a child frame's pose in its parent.
pub fn frame_transform() -> String {
    let rotation = &pose()["properties"]["orientation"];
    object(
        "foxglove.FrameTransform",
        json!({
            "timestamp": time(), "parent_frame_id": {"type": "string"}, "child_frame_id": {"type": "string"},
            "translation": xyz("foxglove.Vector3"), "rotation": rotation,
        }),
    )
}

/// `foxglove.Grid`: a 2D grid of cells (the planning window).
pub fn grid() -> String {
    object(
        "foxglove.Grid",
        json!({
            "timestamp": time(), "frame_id": {"type": "string"}, "pose": pose(),
            "column_count": {"type": "integer", "minimum": 0},
            "cell_size": {"type": "object", "title": "foxglove.Vector2", "properties": {
                "x": {"type": "number"}, "y": {"type": "number"}}},
            "row_stride": {"type": "integer", "minimum": 0}, "cell_stride": {"type": "integer", "minimum": 0},
            "fields": {"type": "array", "items": {"type": "object", "title": "foxglove.PackedElementField", "properties": {
                "name": {"type": "string"}, "offset": {"type": "integer", "minimum": 0},
                "type": {"type": "integer", "description": "foxglove.NumericType: 1 UINT8 ... 8 FLOAT64"}}}},
            "data": {"type": "string", "contentEncoding": "base64"},
        }),
    )
}

/// `foxglove.SceneUpdate`: scene entities (lines, spheres, texts) added or replaced.
pub fn scene_update() -> String {
    let primitive = |extra: Value| {
        let mut p = json!({"pose": pose(), "color": color()});
        p.as_object_mut().expect("an object").extend(extra.as_object().expect("an object").clone());
        json!({"type": "array", "items": {"type": "object", "properties": p}})
    };
    let entity = json!({"type": "object", "title": "foxglove.SceneEntity", "properties": {
        "timestamp": time(), "frame_id": {"type": "string"}, "id": {"type": "string"},
        "lifetime": {"type": "object", "title": "duration", "properties": {
            "sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
        "frame_locked": {"type": "boolean"},
        "metadata": {"type": "array", "items": {"type": "object", "properties": {
            "key": {"type": "string"}, "value": {"type": "string"}}}},
        "spheres": primitive(json!({"size": xyz("foxglove.Vector3")})),
        "cubes": primitive(json!({"size": xyz("foxglove.Vector3")})),
        "lines": primitive(json!({
            "type": {"type": "integer", "description": "0 LINE_STRIP, 1 LINE_LOOP, 2 LINE_LIST"},
            "thickness": {"type": "number"}, "scale_invariant": {"type": "boolean"},
            "points": {"type": "array", "items": xyz("foxglove.Point3")}})),
        "texts": primitive(json!({"billboard": {"type": "boolean"}, "font_size": {"type": "number"},
            "scale_invariant": {"type": "boolean"}, "text": {"type": "string"}})),
    }});
    object(
        "foxglove.SceneUpdate",
        json!({
            "deletions": {"type": "array", "items": {"type": "object", "properties": {
                "timestamp": time(), "type": {"type": "integer"}, "id": {"type": "string"}}}},
            "entities": {"type": "array", "items": entity},
        }),
    )
}

/// `foxglove.Log`: a log line.
pub fn log() -> String {
    object(
        "foxglove.Log",
        json!({
            "timestamp": time(),
            "level": {"type": "integer", "oneOf": [
                {"title": "UNKNOWN", "const": 0}, {"title": "DEBUG", "const": 1}, {"title": "INFO", "const": 2},
                {"title": "WARNING", "const": 3}, {"title": "ERROR", "const": 4}, {"title": "FATAL", "const": 5}]},
            "message": {"type": "string"}, "name": {"type": "string"},
            "file": {"type": "string"}, "line": {"type": "integer", "minimum": 0},
        }),
    )
}

/// `foxglove.CompressedImage`: a camera frame as JPEG or PNG.
pub fn compressed_image() -> String {
    object(
        "foxglove.CompressedImage",
        json!({
            "timestamp": time(), "frame_id": {"type": "string"},
            "data": {"type": "string", "contentEncoding": "base64"},
            "format": {"type": "string", "description": "jpeg or png"},
        }),
    )
}

/// `foxglove.ImageAnnotations`: outlines and labels over a camera image (in pixels).
pub fn image_annotations() -> String {
    let point = json!({"type": "object", "title": "foxglove.Point2", "properties": {
        "x": {"type": "number"}, "y": {"type": "number"}}});
    object(
        "foxglove.ImageAnnotations",
        json!({
            "circles": {"type": "array", "items": {"type": "object"}},
            "points": {"type": "array", "items": {"type": "object", "title": "foxglove.PointsAnnotation", "properties": {
                "timestamp": time(),
                "type": {"type": "integer", "description": "1 POINTS, 2 LINE_LOOP, 3 LINE_STRIP, 4 LINE_LIST"},
                "points": {"type": "array", "items": point},
                "outline_color": color(), "outline_colors": {"type": "array", "items": color()},
                "fill_color": color(), "thickness": {"type": "number"}}}},
            "texts": {"type": "array", "items": {"type": "object", "title": "foxglove.TextAnnotation", "properties": {
                "timestamp": time(), "position": point, "text": {"type": "string"},
                "font_size": {"type": "number"}, "text_color": color(), "background_color": color()}}},
        }),
    )
}
