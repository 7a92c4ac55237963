//! `examples/pipeline.rs` (capture → fit → G1, on the library crates alone) writes the same MMM
//! files as the CLI chain `mmm convert CAPTURE -o human.xml` and
//! `mmm retarget human.xml --robot g1 --smooth -o g1.xml`.
//!
//! The example's source is compiled into this test (its `run` is called in-process), so the test
//! needs no example binary, which `cargo test --test pipeline_example` would not build.

#[path = "../examples/pipeline.rs"]
#[allow(dead_code)] // the example's `main`
mod pipeline;

mod common;
use common::{mmm, s};

#[test]
fn example_writes_what_the_cli_writes() {
    let Some(input) = mmm_testdata::corpus("c3d/pig/PiG_Motion-FlatFoot-Full.c3d") else {
        return;
    };
    let dir = tempfile::tempdir().expect("temp dir");
    let example = pipeline::run(&input, &dir.path().join("example")).expect("example pipeline");

    let cli = dir.path().join("cli");
    std::fs::create_dir(&cli).expect("cli dir");
    let (human, g1) = (cli.join("human.xml"), cli.join("g1.xml"));
    for args in [
        vec!["convert", s(&input), "-o", s(&human)],
        vec![
            "retarget",
            s(&human),
            "--robot",
            "g1",
            "--smooth",
            "-o",
            s(&g1),
        ],
    ] {
        let out = mmm(&args);
        assert!(
            out.status.success(),
            "mmm {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr)
        );
    }

    let read = |p: &std::path::Path| std::fs::read(p).expect("output");
    assert!(
        read(&example.human_xml) == read(&human),
        "the fitted MMM motion differs from mmm convert's"
    );
    assert!(
        read(&example.g1_xml) == read(&g1),
        "the G1 motion differs from mmm retarget --smooth's"
    );
    // The MCAP holds the fitted motion: its skeleton, joint states and recorded markers.
    let mcap = read(&example.human_mcap);
    assert!(mcap.starts_with(b"\x89MCAP0\r\n"), "not an MCAP file");
    let file = mmm::xml::read(&example.g1_xml).expect("G1 motion");
    assert_eq!(file.motions[0].name, "g1");
    assert!(
        file.motions[0].events().is_some(),
        "the capture's events carried to the robot motion"
    );
}
