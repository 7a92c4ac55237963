//! TRC and QTM TSV files of the shared corpus against their oracle JSON (shared/oracle/README.md):
//! labels, counts, rate, units, missing samples exactly; statistics and sample frames within
//! 1e-5 × max(1, |value|).

use std::path::{Path, PathBuf};

use mmm_converters::{capture, MarkerMotion};
use serde_json::Value;

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect("dir")
        .map(|e| e.expect("entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|e| e == "trc" || e == "tsv")
            && !p.ends_with("SOURCES.tsv")
        {
            out.push(p);
        }
    }
}

fn close(a: f64, b: &Value) -> bool {
    b.as_f64()
        .is_some_and(|b| (a - b).abs() <= 1e-5 * b.abs().max(1.0))
}

fn compare(m: &MarkerMotion, o: &Value) -> Vec<String> {
    let mut bad = Vec::new();
    let labels: Vec<&str> = o["labels"]
        .as_array()
        .map(|v| v.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    if labels != m.labels {
        bad.push(format!("labels {:?} vs {labels:?}", m.labels));
    }
    if o["frames"] != m.frames || o["markers"] != m.points() {
        bad.push(format!(
            "{} markers × {} frames vs {} × {}",
            m.points(),
            m.frames,
            o["markers"],
            o["frames"]
        ));
        return bad;
    }
    if !close(m.rate_hz, &o["rate"]) {
        bad.push(format!("rate {} vs {}", m.rate_hz, o["rate"]));
    }
    let units = m
        .units_stored
        .clone()
        .unwrap_or_else(|| m.units.as_str().to_string());
    if o["units"] != units.as_str() {
        bad.push(format!("units {units} vs {}", o["units"]));
    }
    let missing = m.present.iter().filter(|p| !**p).count();
    if o["missing_samples"] != missing {
        bad.push(format!("missing {missing} vs {}", o["missing_samples"]));
    }
    for (p, s) in o["point_stats"]
        .as_array()
        .into_iter()
        .flatten()
        .enumerate()
    {
        let vals: Vec<[f64; 3]> = (0..m.frames).filter_map(|f| m.position(f, p)).collect();
        if s["valid"] != vals.len() {
            bad.push(format!("point {p}: valid {} vs {}", vals.len(), s["valid"]));
            continue;
        }
        for axis in 0..vals.first().map_or(0, |_| 3) {
            let mean = vals.iter().map(|v| v[axis]).sum::<f64>() / vals.len() as f64;
            let min = vals.iter().map(|v| v[axis]).fold(f64::INFINITY, f64::min);
            let max = vals
                .iter()
                .map(|v| v[axis])
                .fold(f64::NEG_INFINITY, f64::max);
            if !close(mean, &s["mean"][axis])
                || !close(min, &s["min"][axis])
                || !close(max, &s["max"][axis])
            {
                bad.push(format!(
                    "point {p} axis {axis}: {mean}/{min}/{max} vs {}",
                    s["mean"][axis]
                ));
            }
        }
    }
    for sf in o["sample_frames"].as_array().into_iter().flatten() {
        let f = sf["index"].as_u64().unwrap_or(0) as usize;
        if !sf["time"].is_null() && !close(m.time_s(f), &sf["time"]) {
            bad.push(format!("frame {f}: time {} vs {}", m.time_s(f), sf["time"]));
        }
        for (p, want) in sf["xyz"].as_array().into_iter().flatten().enumerate() {
            let ok = match (m.position(f, p), want) {
                (None, Value::Null) => true,
                (Some(v), Value::Array(w)) => (0..3).all(|i| close(v[i], &w[i])),
                _ => false,
            };
            if !ok {
                bad.push(format!(
                    "frame {f} point {p}: {:?} vs {want}",
                    m.position(f, p)
                ));
            }
        }
    }
    bad
}

#[test]
fn every_corpus_trc_and_tsv_matches_its_oracle() {
    let (Some(corpus), Some(oracle)) = (mmm_testdata::corpus("text"), mmm_testdata::oracle("text"))
    else {
        return;
    };
    let mut list = Vec::new();
    files(&corpus, &mut list);
    assert!(list.len() >= 20, "only {} text files", list.len());
    let mut failures = Vec::new();
    for path in &list {
        let rel = path.strip_prefix(&corpus).expect("under corpus");
        let doc: Value = serde_json::from_str(
            &std::fs::read_to_string(oracle.join(format!("{}.json", rel.display())))
                .expect("oracle"),
        )
        .expect("json");
        let got = capture::read(path);
        match (doc["readable"].as_bool(), got) {
            (Some(true), Ok(c)) => {
                if c.format.as_str() != doc["format"] {
                    failures.push(format!(
                        "{}: format {:?} vs {}",
                        rel.display(),
                        c.format,
                        doc["format"]
                    ));
                }
                // The oracle holds the file's own axes; the reader turned them into MMM's.
                let mut markers = c.markers.clone();
                mmm_converters::axes::to_file_axes(&mut markers, c.up.up);
                let bad = compare(&markers, &doc);
                if !bad.is_empty() {
                    failures.push(format!(
                        "{}:\n    {}",
                        rel.display(),
                        bad[..bad.len().min(6)].join("\n    ")
                    ));
                }
            }
            (Some(true), Err(e)) => failures.push(format!("{}: {e}", rel.display())),
            (_, Ok(c)) => failures.push(format!(
                "{}: oracle cannot read it, we read {} frames",
                rel.display(),
                c.markers.frames
            )),
            (_, Err(e)) => eprintln!("{}: typed error as expected: {e}", rel.display()),
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} differ:\n{}",
        failures.len(),
        list.len(),
        failures.join("\n")
    );
}

#[test]
fn truncated_trc_names_the_line() {
    let Some(p) = mmm_testdata::corpus("text/btkdata/Input/TRCSamples/Truncated.trc") else {
        return;
    };
    let e = capture::read(&p).expect_err("truncated");
    assert!(
        e.to_string().contains("Truncated.trc") && e.to_string().contains("truncated TRC header"),
        "{e}"
    );
    assert_eq!(e.place(), Some(&mmm_converters::Place::Line(2)));
}
