//! Mimic relations shared by the URDF and MJCF loaders: `value = multiplier · source + offset`,
//! chains of mimics composed onto one non-mimic source.

use std::collections::HashMap;

use mmm::kinematics::{Mimic, Node};

/// A mimic tag of one node: `(source joint, multiplier, offset)` in tree units, if it has one.
pub(crate) type MimicTag = Option<(String, f64, f64)>;

/// Turns the per-node mimic tags `(source joint, multiplier, offset)` into [`Mimic`] relations onto
/// a non-mimic source, composing chains. `joint_names` maps joint names to node indices. On error:
/// the mimic joint's name and what is wrong.
pub(crate) fn resolve(
    nodes: &mut [Node],
    mimics: &[MimicTag],
    joint_names: &HashMap<&str, usize>,
) -> Result<(), (String, String)> {
    for i in 0..nodes.len() {
        let Some((source, multiplier, offset)) = &mimics[i] else {
            continue;
        };
        let name = nodes[i].name.clone();
        if !nodes[i].joint.is_movable() {
            continue; // a mimic tag on a fixed joint has nothing to drive
        }
        let (mut multiplier, mut offset) = (*multiplier, *offset);
        let mut current = source.clone();
        let mut steps = 0;
        let source_node = loop {
            let &k = joint_names.get(current.as_str()).ok_or_else(|| {
                (
                    name.clone(),
                    format!("mimics `{current}`, which is not a joint"),
                )
            })?;
            match &mimics[k] {
                Some((next, m, o)) if nodes[k].joint.is_movable() => {
                    // value = multiplier · (m · next + o) + offset
                    offset += multiplier * o;
                    multiplier *= m;
                    current = next.clone();
                }
                _ => break k,
            }
            steps += 1;
            if steps > mimics.len() {
                return Err((name, "its mimic chain is a cycle".into()));
            }
        };
        if source_node == i || !nodes[source_node].joint.is_movable() {
            return Err((
                name,
                format!("mimics `{}`, which does not move", nodes[source_node].name),
            ));
        }
        nodes[i].mimic = Some(Mimic {
            source: source_node,
            multiplier,
            offset,
        });
    }
    Ok(())
}
