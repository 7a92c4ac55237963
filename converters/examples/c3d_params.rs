//! Print a C3D file's groups and parameters: `cargo run --example c3d_params -- FILE.c3d`.

fn main() {
    let Some(path) = std::env::args_os().nth(1) else {
        eprintln!("usage: c3d_params FILE.c3d");
        std::process::exit(2);
    };
    match mmm_converters::c3d::read(std::path::Path::new(&path)) {
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
        Ok(c) => {
            println!("{:?} {:?} header {:?}", c.processor, c.storage, c.header);
            for g in &c.parameters.groups {
                println!("group {} {} {:?}", g.id, g.name, g.description);
                for p in c.parameters.params.iter().filter(|p| p.group_id == g.id) {
                    let v = match p.data_type {
                        mmm_converters::c3d::DataType::Char => format!("{:?}", p.strings()),
                        _ => format!("{:?}", &p.numbers()[..p.numbers().len().min(12)]),
                    };
                    println!(
                        "  {}:{} {:?} {:?} @{} = {v}",
                        g.name, p.name, p.data_type, p.dims, p.offset
                    );
                }
            }
            let orphans = c
                .parameters
                .params
                .iter()
                .filter(|p| !c.parameters.groups.iter().any(|g| g.id == p.group_id));
            for p in orphans {
                println!("  orphan group {} :{} @{}", p.group_id, p.name, p.offset);
            }
            println!("layout {:?}", c.layout);
            let m = &c.markers;
            for p in 0..m.points().min(4) {
                let v: Vec<[f64; 3]> = (0..m.frames).filter_map(|f| m.position(f, p)).collect();
                let max = (0..3)
                    .map(|a| v.iter().map(|x| x[a]).fold(f64::MIN, f64::max))
                    .collect::<Vec<_>>();
                let min = (0..3)
                    .map(|a| v.iter().map(|x| x[a]).fold(f64::MAX, f64::min))
                    .collect::<Vec<_>>();
                println!(
                    "point {p} {}: {} valid, min {min:?} max {max:?}",
                    m.labels[p],
                    v.len()
                );
            }
        }
    }
}
