//! Prints each joint's world axis at the zero pose (robot frame: x forward, y left, z up), to
//! write and check profile signs. `cargo run -p mmm-robots --example robot_axes -- g1`
#![allow(clippy::unwrap_used, clippy::expect_used)]
use mmm::ModelPose;
fn main() {
    let spec = std::env::args().nth(1).expect("robot");
    let robot = mmm_robots::load_robot(&spec, mmm_robots::MimicMode::Enforce).unwrap();
    let tree = robot.tree();
    let mut ws = tree.workspace();
    let q = vec![0.0; tree.dof_count()];
    tree.forward(&ModelPose::IDENTITY, &q, &mut ws);
    for (d, &n) in tree.dof_nodes().iter().enumerate() {
        let node = tree.node(n);
        let axis = ws.node_world(n).rotation.matrix() * node.joint.axis().unwrap().into_inner();
        let p = ws.node_world(n).translation.vector;
        println!("{:30} axis [{:5.2} {:5.2} {:5.2}] at [{:7.1} {:7.1} {:7.1}] mm  lim {:.2}..{:.2} v {:.1}", node.name, axis.x, axis.y, axis.z, p.x, p.y, p.z, node.limits.lo, node.limits.hi, robot.velocity_limits()[d]);
    }
}
