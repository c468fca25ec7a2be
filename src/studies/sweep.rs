//! Sweeps: the variants of a scene that `rockdem sweep` runs, one per value of one field.
//!
//! Any field can be swept: the scene is turned into a JSON tree, the dotted path (e.g.
//! `joints.layered.angle_deg`) is set to the value, and the tree is read back as a scene and
//! validated like a file, so a bad path or value is refused before anything runs.

use crate::scene::{Scene, SceneError};
use serde_json::Value;

/// One scenario of a sweep.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Position in the sweep, from 0.
    pub index: usize,
    pub value: f64,
    /// Folder name: `07_joints.strength_ratio=0.05`.
    pub name: String,
    pub scene: Scene,
}

/// The scene with `field` set to `value`.
pub fn with_field(scene: &Scene, field: &str, value: f64, file: &str) -> Result<Scene, SceneError> {
    let invalid = |message: String| SceneError::Invalid {
        file: file.to_string(),
        field: "sweep.field".into(),
        value: field.to_string(),
        message,
    };
    let mut tree = serde_json::to_value(scene).expect("a scene is plain data");
    let mut node = &mut tree;
    let parts: Vec<&str> = field.split('.').collect();
    for (k, part) in parts.iter().enumerate() {
        let Value::Object(map) = node else {
            return Err(invalid(format!(
                "`{}` is not a group of fields",
                parts[..k].join(".")
            )));
        };
        let Some(next) = map.get_mut(*part) else {
            return Err(invalid(format!(
                "the scene has no field `{}`",
                parts[..=k].join(".")
            )));
        };
        node = next;
    }
    if node.is_object() || node.is_array() {
        return Err(invalid("the swept field must be a number".into()));
    }
    *node = serde_json::json!(value);
    let mut varied: Scene = serde_json::from_value(tree)
        .map_err(|e| invalid(format!("cannot take the value {value}: {e}")))?;
    varied.sweep = None;
    varied.validate(file)?;
    Ok(varied)
}

/// The scenarios a scene's sweep defines (none without a `sweep`).
pub fn scenarios(scene: &Scene, file: &str) -> Result<Vec<Scenario>, SceneError> {
    let Some(sweep) = &scene.sweep else {
        return Ok(Vec::new());
    };
    sweep
        .values
        .iter()
        .enumerate()
        .map(|(index, &value)| {
            let mut s = with_field(scene, &sweep.field, value, file)?;
            let short = sweep.field.rsplit('.').next().unwrap_or(&sweep.field);
            s.name = format!("{} {short}={value}", scene.name);
            Ok(Scenario {
                index,
                value,
                name: format!("{index:02}_{short}={value}"),
                scene: s,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nested_optional_field_is_set_and_a_wrong_path_is_refused() {
        let base = Scene::from_ron_str(
            "Scene(version: 1, joints: (layered: Some((angle_deg: 30.0))))",
            "t.ron",
        )
        .unwrap();
        let s = with_field(&base, "joints.layered.angle_deg", 60.0, "t.ron").unwrap();
        assert_eq!(s.joints.layered.unwrap().angle_deg, 60.0);
        let s = with_field(&base, "joints.strength_ratio", 0.05, "t.ron").unwrap();
        assert_eq!(s.joints.strength_ratio, Some(0.05));
        let e = with_field(&base, "joints.strenght_ratio", 0.05, "t.ron").unwrap_err();
        assert!(
            e.to_string().contains("no field `joints.strenght_ratio`"),
            "{e}"
        );
        let e = with_field(&base, "specimen.porosity", 2.0, "t.ron").unwrap_err();
        assert!(e.to_string().contains("specimen.porosity"), "{e}");
    }
}
