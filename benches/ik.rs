//! One inverse-kinematics solve on the demo walk (a CMU-style skeleton): a leg's two bones
//! solved exactly (the target is 2 us at most), and a four-bone chain up the spine by FABRIK.

use bvh_studio::edit::ik::{EndOrientation, IkGoal, solve};
use bvh_studio::motion::{ForwardKinematics, Pose, PositionChannels};
use criterion::{Criterion, criterion_group, criterion_main};

fn ik(c: &mut Criterion) {
    let clip = bvh_studio::demo::demo_clip();
    let skeleton = &clip.skeleton;
    let row = clip.motion.frame(40).to_vec();
    let mut pose = Pose::default();
    ForwardKinematics::new(skeleton, PositionChannels::Replace).evaluate_row(&row, &mut pose);
    let position = |name: &str| -> glam::Vec3 {
        let joint = skeleton.find(name).expect("a joint of the demo");
        pose.world_from_joint[joint.index()].translation.into()
    };
    let mut group = c.benchmark_group("inverse kinematics");
    let leg = IkGoal {
        end: skeleton.find("LeftFoot").expect("a foot"),
        bones: 2,
        target: position("LeftFoot") + glam::Vec3::new(4.0, 9.0, 6.0),
        pole: None,
        end_orientation: EndOrientation::Keep,
    };
    group.bench_function("a leg, two bones (analytic)", |b| {
        b.iter(|| std::hint::black_box(solve(skeleton, &pose, &row, &leg)))
    });
    let spine = IkGoal {
        end: skeleton.find("Head").expect("a head"),
        bones: 4,
        target: position("Head") + glam::Vec3::new(8.0, -5.0, 4.0),
        pole: None,
        end_orientation: EndOrientation::Follow,
    };
    group.bench_function("hips to head, four bones (FABRIK)", |b| {
        b.iter(|| std::hint::black_box(solve(skeleton, &pose, &row, &spine)))
    });
    group.finish();
}

criterion_group!(benches, ik);
criterion_main!(benches);
