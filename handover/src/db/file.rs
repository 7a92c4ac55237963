//! The versioned, checksummed `.mmmdb` file (layout in the [module docs](super)): header, payload
//! writer and bounds-checked reader, and the structural validation of a loaded database.

use super::{ClipInfo, Database, Meta};
use crate::error::{Error, Result};
use crate::graph::{ClipEdges, Graph, LayerGraphs};
use crate::search::emission::emission;
use crate::tree::{Cluster, Gaussian, Layer, Tree, NONE};
use std::path::Path;

const MAGIC: &[u8; 8] = b"MMMHODB\0";
/// Version of the file format written by [`Database::save`].
pub const FORMAT_VERSION: u32 = 2;
/// Bytes before the payload: magic, version, payload length, CRC-32.
pub(super) const HEADER_LEN: usize = 24;

impl Database {
    /// Serialises to bytes (header + checksummed payload).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer::default();
        let meta = serde_json::to_vec(&self.meta).unwrap_or_default();
        w.bytes(&meta);
        w.u32(self.clips.len() as u32);
        for c in &self.clips {
            w.bytes(c.name.as_bytes());
            w.u64(c.start);
            w.u64(c.frames);
        }
        w.u32s(&self.tree.perm);
        w.u32(self.tree.clusters.len() as u32);
        for c in &self.tree.clusters {
            w.u32(c.lo);
            w.u32(c.hi);
            for g in [&c.passer, &c.receiver] {
                w.f64s(&g.mean);
                w.f64s(&g.cov);
            }
            w.f64s(&c.receiver_joints);
        }
        w.u32(self.tree.layers.len() as u32);
        for (layer, g) in self.tree.layers.iter().zip(&self.graphs) {
            write_layer(&mut w, layer, g);
        }
        let payload = w.0;
        let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&crc32(&payload).to_le_bytes());
        out.extend_from_slice(&payload);
        out
    }

    /// Writes the database file.
    pub fn save(&self, path: &Path) -> Result<()> {
        std::fs::write(path, self.to_bytes()).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Reads a database file.
    pub fn load(path: &Path) -> Result<Database> {
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Database::from_bytes(&bytes)
    }

    /// Parses and validates a database from bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Database> {
        let payload = check_header(bytes)?;
        let mut r = Reader {
            buf: payload,
            pos: 0,
            base: HEADER_LEN,
        };
        let meta_at = r.offset();
        let meta: Meta = serde_json::from_slice(r.bytes()?)
            .map_err(|e| Error::corrupt(meta_at, format!("metadata JSON: {e}")))?;
        let (d, e) = (6 * meta.passer_labels.len(), 6 * meta.receiver_labels.len());
        let clips = read_clips(&mut r)?;
        let perm = r.u32s()?;
        let clusters = read_clusters(&mut r, (d, e, meta.receiver_joints.len()), perm.len())?;
        let n_layers = r.count(1)?;
        let mut layers = Vec::with_capacity(n_layers);
        let mut graphs = Vec::with_capacity(n_layers);
        for _ in 0..n_layers {
            let (layer, g) = read_layer(&mut r, clusters.len(), clips.len())?;
            layers.push(layer);
            graphs.push(g);
        }
        if r.pos != r.buf.len() {
            return Err(Error::corrupt(r.offset(), "trailing bytes"));
        }
        let tree = Tree {
            clusters,
            layers,
            perm,
        };
        validate(&tree, &clips, &meta, HEADER_LEN)?;
        let emission = emission(&tree, d, meta.params.cov_reg);
        Ok(Database {
            meta,
            clips,
            tree,
            graphs,
            emission,
        })
    }
}

fn write_layer(w: &mut Writer, layer: &Layer, g: &LayerGraphs) {
    w.u32s(&layer.cluster);
    w.u32s(&layer.parent);
    w.u32s(&layer.first_child);
    w.bytes(&layer.child_count);
    w.u32s(&g.global.row_ptr);
    w.u32s(&g.global.to);
    w.u32s(&g.global.count);
    w.u32(g.clips.len() as u32);
    for edges in &g.clips {
        let flat: Vec<u32> = edges.iter().flat_map(|e| [e.0, e.1, e.2]).collect();
        w.u32s(&flat);
    }
}

fn check_header(bytes: &[u8]) -> Result<&[u8]> {
    if bytes.len() < HEADER_LEN {
        return Err(Error::corrupt(
            bytes.len(),
            "file shorter than the 24-byte header",
        ));
    }
    if &bytes[..8] != MAGIC {
        return Err(Error::corrupt(0, "not a handover database (bad magic)"));
    }
    let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
    if version != FORMAT_VERSION {
        return Err(Error::corrupt(
            8,
            format!("format version {version}, this build reads {FORMAT_VERSION}"),
        ));
    }
    let mut len8 = [0u8; 8];
    len8.copy_from_slice(&bytes[12..20]);
    let len = u64::from_le_bytes(len8);
    let actual = (bytes.len() - HEADER_LEN) as u64;
    if len != actual {
        return Err(Error::corrupt(
            12,
            format!("payload length {len}, file holds {actual}"),
        ));
    }
    let crc = u32::from_le_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]);
    let payload = &bytes[HEADER_LEN..];
    if crc32(payload) != crc {
        return Err(Error::corrupt(20, "payload checksum mismatch"));
    }
    Ok(payload)
}

fn read_clips(r: &mut Reader) -> Result<Vec<ClipInfo>> {
    let n = r.count(20)?;
    let mut clips = Vec::with_capacity(n);
    for _ in 0..n {
        let at = r.offset();
        let name = String::from_utf8(r.bytes()?.to_vec())
            .map_err(|_| Error::corrupt(at, "clip name is not UTF-8"))?;
        clips.push(ClipInfo {
            name,
            start: r.u64()?,
            frames: r.u64()?,
        });
    }
    Ok(clips)
}

fn read_clusters(
    r: &mut Reader,
    (d, e, j): (usize, usize, usize),
    frames: usize,
) -> Result<Vec<Cluster>> {
    let n = r.count(8)?;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let at = r.offset();
        let (lo, hi) = (r.u32()?, r.u32()?);
        if lo >= hi || hi as usize > frames {
            return Err(Error::corrupt(
                at,
                format!("cluster range {lo}..{hi} of {frames} frames"),
            ));
        }
        let passer = read_gaussian(r, d)?;
        let receiver = read_gaussian(r, e)?;
        let joints_at = r.offset();
        let receiver_joints = r.f64s()?;
        if receiver_joints.len() != j {
            return Err(Error::corrupt(
                joints_at,
                format!("{} joint means, expected {j}", receiver_joints.len()),
            ));
        }
        out.push(Cluster {
            lo,
            hi,
            passer,
            receiver,
            receiver_joints,
        });
    }
    if out.is_empty() {
        return Err(Error::corrupt(r.offset(), "no cluster"));
    }
    Ok(out)
}

fn read_gaussian(r: &mut Reader, d: usize) -> Result<Gaussian> {
    let at = r.offset();
    let mean = r.f64s()?;
    let cov = r.f64s()?;
    if mean.len() != d || cov.len() != d * d {
        return Err(Error::corrupt(
            at,
            format!(
                "Gaussian of dimension {} / {}, expected {d}",
                mean.len(),
                cov.len()
            ),
        ));
    }
    Ok(Gaussian { mean, cov })
}

fn read_layer(r: &mut Reader, clusters: usize, clips: usize) -> Result<(Layer, LayerGraphs)> {
    let at = r.offset();
    let layer = Layer {
        cluster: r.u32s()?,
        parent: r.u32s()?,
        first_child: r.u32s()?,
        child_count: r.bytes()?.to_vec(),
    };
    let n = layer.len();
    if n == 0
        || [
            layer.parent.len(),
            layer.first_child.len(),
            layer.child_count.len(),
        ] != [n; 3]
    {
        return Err(Error::corrupt(at, "layer arrays of different lengths"));
    }
    if layer.cluster.iter().any(|&c| c as usize >= clusters) {
        return Err(Error::corrupt(at, "node refers to a missing cluster"));
    }
    let gat = r.offset();
    let (row_ptr, to, count) = (r.u32s()?, r.u32s()?, r.u32s()?);
    let global = checked_graph(n, row_ptr, to, count)
        .ok_or_else(|| Error::corrupt(gat, "invalid transition graph"))?;
    let cat = r.offset();
    if r.count(4)? != clips {
        return Err(Error::corrupt(
            cat,
            "clip graph count differs from clip count",
        ));
    }
    let mut per_clip = Vec::with_capacity(clips);
    for _ in 0..clips {
        let eat = r.offset();
        per_clip.push(
            checked_edges(n, &r.u32s()?)
                .ok_or_else(|| Error::corrupt(eat, "invalid clip graph"))?,
        );
    }
    Ok((
        layer,
        LayerGraphs {
            global,
            clips: per_clip,
        },
    ))
}

fn checked_graph(n: usize, row_ptr: Vec<u32>, to: Vec<u32>, count: Vec<u32>) -> Option<Graph> {
    if row_ptr.len() != n + 1 || to.len() != count.len() || row_ptr[0] != 0 {
        return None;
    }
    if row_ptr.windows(2).any(|w| w[0] > w[1]) || row_ptr[n] as usize != to.len() {
        return None;
    }
    let mut row_total = vec![0u32; n];
    for m in 0..n {
        let row = row_ptr[m] as usize..row_ptr[m + 1] as usize;
        if to[row.clone()].windows(2).any(|w| w[0] >= w[1])
            || to[row.clone()].iter().any(|&t| t as usize >= n)
        {
            return None;
        }
        row_total[m] = count[row].iter().try_fold(0u32, |a, &c| a.checked_add(c))?;
    }
    Some(Graph::from_parts(row_ptr, to, count, row_total))
}

fn checked_edges(n: usize, flat: &[u32]) -> Option<ClipEdges> {
    if flat.len() % 3 != 0 {
        return None;
    }
    let edges: ClipEdges = flat.chunks_exact(3).map(|c| (c[0], c[1], c[2])).collect();
    let ok = edges
        .iter()
        .all(|e| (e.0 as usize) < n && (e.1 as usize) < n)
        && edges
            .windows(2)
            .all(|w| (w[0].0, w[0].1) < (w[1].0, w[1].1));
    ok.then_some(edges)
}

/// Structural checks a search relies on: tree links consistent, clips tile the frames.
fn validate(tree: &Tree, clips: &[ClipInfo], meta: &Meta, at: usize) -> Result<()> {
    let bad = |what: &str| Err(Error::corrupt(at, what.to_string()));
    let frames = tree.perm.len();
    let mut seen = vec![false; frames];
    for &f in &tree.perm {
        match seen.get_mut(f as usize) {
            Some(s) if !*s => *s = true,
            _ => return bad("frame permutation is not a permutation"),
        }
    }
    let mut next = 0u64;
    for c in clips {
        if c.start != next || c.frames == 0 {
            return bad("clips do not tile the frames");
        }
        next = c.start.saturating_add(c.frames);
    }
    if next as usize != frames || meta.passer_labels.is_empty() {
        return bad("clip frames differ from the sample count, or no passer marker");
    }
    if tree.layers.is_empty() || tree.layers[0].len() != 1 {
        return bad("layer 0 must hold the root alone");
    }
    for l in 0..tree.layers.len() {
        let layer = &tree.layers[l];
        let below = tree.layers.get(l + 1).map_or(0, Layer::len);
        for k in 0..layer.len() {
            let kids = layer.children(k as u32);
            let ok = if l + 1 == tree.layers.len() {
                kids.is_empty()
            } else {
                !kids.is_empty()
                    && kids.end as usize <= below
                    && layer.child_count[k] <= 2
                    && kids
                        .clone()
                        .all(|c| tree.layers[l + 1].parent[c as usize] == k as u32)
            };
            if !ok {
                return bad("inconsistent parent/child links");
            }
        }
        if l == 0 && layer.parent[0] != NONE {
            return bad("root has a parent");
        }
    }
    Ok(())
}

#[derive(Default)]
struct Writer(Vec<u8>);

impl Writer {
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.0.extend_from_slice(b);
    }
    fn u32s(&mut self, v: &[u32]) {
        self.u64(v.len() as u64);
        v.iter()
            .for_each(|x| self.0.extend_from_slice(&x.to_le_bytes()));
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        v.iter()
            .for_each(|x| self.0.extend_from_slice(&x.to_le_bytes()));
    }
}

struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
    /// Offset of `buf` in the file, for error messages.
    base: usize,
}

impl<'a> Reader<'a> {
    fn offset(&self) -> usize {
        self.base + self.pos
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.buf.len());
        let Some(end) = end else {
            return Err(Error::corrupt(
                self.offset(),
                format!("truncated: {n} bytes needed"),
            ));
        };
        let out = &self.buf[self.pos..end];
        self.pos = end;
        Ok(out)
    }

    fn u32(&mut self) -> Result<u32> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn u64(&mut self) -> Result<u64> {
        let mut a = [0u8; 8];
        a.copy_from_slice(self.take(8)?);
        Ok(u64::from_le_bytes(a))
    }

    /// A u32 element count whose elements (at least `min_size` bytes each) must fit in the rest.
    fn count(&mut self, min_size: usize) -> Result<usize> {
        let at = self.offset();
        let n = self.u32()? as usize;
        if n.saturating_mul(min_size) > self.buf.len() - self.pos {
            return Err(Error::corrupt(at, format!("count {n} exceeds the file")));
        }
        Ok(n)
    }

    /// A u64 length followed by that many elements of `size` bytes; the slice of raw bytes.
    fn array(&mut self, size: usize) -> Result<&'a [u8]> {
        let at = self.offset();
        let n = self.u64()?;
        let bytes = usize::try_from(n).ok().and_then(|n| n.checked_mul(size));
        match bytes {
            Some(b) if b <= self.buf.len() - self.pos => self.take(b),
            _ => Err(Error::corrupt(
                at,
                format!("array length {n} exceeds the file"),
            )),
        }
    }

    fn bytes(&mut self) -> Result<&'a [u8]> {
        self.array(1)
    }

    fn u32s(&mut self) -> Result<Vec<u32>> {
        let raw = self.array(4)?;
        Ok(raw
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }

    fn f64s(&mut self) -> Result<Vec<f64>> {
        let raw = self.array(8)?;
        Ok(raw
            .chunks_exact(8)
            .map(|c| {
                let mut a = [0u8; 8];
                a.copy_from_slice(c);
                f64::from_le_bytes(a)
            })
            .collect())
    }
}

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), table-driven.
pub fn crc32(data: &[u8]) -> u32 {
    const TABLE: [u32; 256] = crc_table();
    let mut crc = !0u32;
    for &b in data {
        crc = TABLE[((crc ^ u32::from(b)) & 0xff) as usize] ^ (crc >> 8);
    }
    !crc
}

const fn crc_table() -> [u32; 256] {
    let mut t = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
}
