//! The BVH writer, following Blender's importer rules (`io_anim_bvh/import_bvh.py`): `{` on its own
//! line after each `ROOT`/`JOINT`/`End Site`, `OFFSET` before `CHANNELS`, `MOTION`, `Frames:` and
//! `Frame Time:` on their own lines, one frame per line. Numbers are the shortest text that parses
//! back to the same `f64`, so [`super::parse`] of the output gives back the exact values.

use std::io::{self, Write};

use mmm::xml::format_f64;

use super::{Bvh, MAX_DEPTH};

/// Write `bvh` as BVH text.
///
/// Errors (`InvalidInput`) when the hierarchy is not depth-first (a parent after its child), an
/// end site has channels or children, or the values do not fill frames × channels. Whitespace in
/// joint names becomes `_` (as Blender would do on import).
pub fn write(bvh: &Bvh, w: &mut impl Write) -> io::Result<()> {
    check(bvh)?;
    let mut out = Vec::with_capacity(1 << 16);
    out.extend_from_slice(b"HIERARCHY\n");
    hierarchy(bvh, &mut out, w)?;
    out.extend_from_slice(b"MOTION\n");
    out.extend_from_slice(format!("Frames: {}\nFrame Time: ", bvh.frames).as_bytes());
    format_f64(&mut out, bvh.frame_time_s);
    out.push(b'\n');
    let per_frame = bvh.channel_count();
    for f in 0..bvh.frames {
        for (k, &v) in bvh.values[f * per_frame..(f + 1) * per_frame]
            .iter()
            .enumerate()
        {
            if k > 0 {
                out.push(b' ');
            }
            format_f64(&mut out, v);
        }
        out.push(b'\n');
        if out.len() > 1 << 16 {
            w.write_all(&out)?;
            out.clear();
        }
    }
    w.write_all(&out)
}

fn invalid(what: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, what)
}

fn check(bvh: &Bvh) -> io::Result<()> {
    if bvh.joints.is_empty() {
        return Err(invalid("a BVH needs at least one joint".into()));
    }
    // Depth-first: each joint's parent is on the path of open blocks from the previous joint.
    let mut path: Vec<usize> = Vec::new();
    for (j, joint) in bvh.joints.iter().enumerate() {
        while path.last().is_some_and(|&o| Some(o) != joint.parent) {
            path.pop();
        }
        if path.last().copied() != joint.parent {
            return Err(invalid(format!(
                "joint {:?} is not in depth-first order after its parent",
                joint.name
            )));
        }
        path.push(j);
        if joint.end_site && !joint.channels.is_empty() {
            return Err(invalid(format!("end site {:?} has channels", joint.name)));
        }
        if joint.parent.is_some_and(|p| bvh.joints[p].end_site) {
            return Err(invalid(format!(
                "joint {:?} is a child of an end site",
                joint.name
            )));
        }
        if joint.end_site && joint.parent.is_none() {
            return Err(invalid(format!("end site {:?} has no parent", joint.name)));
        }
    }
    let wanted = bvh.frames.checked_mul(bvh.channel_count());
    if wanted != Some(bvh.values.len()) || bvh.values.iter().any(|v| !v.is_finite()) {
        return Err(invalid(format!(
            "{} values (all finite?) for {} frames × {} channels",
            bvh.values.len(),
            bvh.frames,
            bvh.channel_count()
        )));
    }
    if !bvh.frame_time_s.is_finite() || bvh.frame_time_s < 0.0 {
        return Err(invalid(format!("frame time {} s", bvh.frame_time_s)));
    }
    Ok(())
}

/// Tabs of indentation at most: one per level up to the reader's depth cap and the end site's
/// contents below it; deeper blocks (a hierarchy built in code) are indented flatly, so the text
/// grows linearly with the number of joints, never with the square of the depth.
const MAX_INDENT: usize = MAX_DEPTH + 1;

/// The joint blocks, passed on to `w` every 64 KiB. Joints are depth-first (checked), so one pass
/// with a stack of open blocks writes them: before a joint, close every open block that is not
/// its parent.
fn hierarchy(bvh: &Bvh, out: &mut Vec<u8>, w: &mut impl Write) -> io::Result<()> {
    let indent =
        |out: &mut Vec<u8>, d: usize| out.extend(std::iter::repeat_n(b'\t', d.min(MAX_INDENT)));
    let mut open: Vec<usize> = Vec::new();
    for (j, joint) in bvh.joints.iter().enumerate() {
        if out.len() > 1 << 16 {
            w.write_all(out)?;
            out.clear();
        }
        while open.last().is_some_and(|&o| Some(o) != joint.parent) {
            open.pop();
            indent(out, open.len());
            out.extend_from_slice(b"}\n");
        }
        let depth = open.len();
        indent(out, depth);
        if joint.end_site {
            out.extend_from_slice(b"End Site\n");
        } else {
            let keyword = if joint.parent.is_none() {
                "ROOT"
            } else {
                "JOINT"
            };
            let name: String = joint
                .name
                .chars()
                .map(|c| if c.is_whitespace() { '_' } else { c })
                .collect();
            out.extend_from_slice(format!("{keyword} {name}\n").as_bytes());
        }
        indent(out, depth);
        out.extend_from_slice(b"{\n");
        indent(out, depth + 1);
        out.extend_from_slice(b"OFFSET");
        for v in joint.offset {
            out.push(b' ');
            format_f64(out, v);
        }
        out.push(b'\n');
        if !joint.end_site {
            indent(out, depth + 1);
            out.extend_from_slice(format!("CHANNELS {}", joint.channels.len()).as_bytes());
            for c in &joint.channels {
                out.extend_from_slice(format!(" {}", c.name()).as_bytes());
            }
            out.push(b'\n');
        }
        open.push(j);
    }
    while open.pop().is_some() {
        indent(out, open.len());
        out.extend_from_slice(b"}\n");
        if out.len() > 1 << 16 {
            w.write_all(out)?;
            out.clear();
        }
    }
    Ok(())
}
