//! Trails and ghosts of ten characters while playing: the CPU work one drawn frame adds (the
//! trails' new points and instances, the ghosts' poses and limbs), measured as the session's
//! whole frame (poses and scene) with them on and, for the difference, off.

use bvh_studio::scene::trails::{GhostSettings, GhostSpan, TrailJoints, TrailSettings};
use bvh_studio::session::{DisplayCommand, NewCharacter, PlaybackCommand, Session};
use criterion::{Criterion, criterion_group, criterion_main};

/// Ten demo walks side by side.
fn session() -> Session {
    let characters = (0..10)
        .map(|index| {
            NewCharacter::without_file(format!("walk {index}"), bvh_studio::demo::demo_clip())
        })
        .collect();
    Session::new(characters, 16.0 / 9.0)
}

/// One drawn frame while playing: a frame on, the poses and the scene.
fn frame(session: &mut Session) -> usize {
    session.apply(PlaybackCommand::StepFrames(1));
    session.update_poses();
    session.scene_view(16.0 / 9.0).limbs.len()
}

fn trails(c: &mut Criterion) {
    let mut group = c.benchmark_group("trails and ghosts");
    let mut plain = session();
    group.bench_function("10 characters, neither", |b| b.iter(|| frame(&mut plain)));
    let mut shown = session();
    shown.apply(DisplayCommand::SetTrails(TrailSettings {
        shown: true,
        joints: TrailJoints::HandsAndFeet,
        frames_each_side: Some(30),
    }));
    shown.apply(DisplayCommand::SetGhosts(GhostSettings {
        shown: true,
        span: GhostSpan::Around {
            count: 2,
            spacing: 10,
        },
    }));
    frame(&mut shown);
    group.bench_function(
        "10 characters, trails of hands and feet (30 frames each side) and 4 ghosts",
        |b| b.iter(|| frame(&mut shown)),
    );
    group.finish();
}

criterion_group!(benches, trails);
criterion_main!(benches);
