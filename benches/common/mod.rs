//! A CMU-style BVH file (31 joints, 96 channels, 4-decimal values) of any size, generated the
//! same way every run, for the benchmarks.

/// (name, parent index, offset, has End Site)
const JOINTS: [(&str, Option<usize>, [f32; 3], bool); 31] = [
    ("Hips", None, [0.0, 0.0, 0.0], false),
    ("LHipJoint", Some(0), [0.0, 0.0, 0.0], false),
    ("LeftUpLeg", Some(1), [1.65, -1.8, 0.9], false),
    ("LeftLeg", Some(2), [2.6, -7.1, 0.0], false),
    ("LeftFoot", Some(3), [2.6, -7.3, 0.0], false),
    ("LeftToeBase", Some(4), [0.0, -0.4, 2.1], true),
    ("RHipJoint", Some(0), [0.0, 0.0, 0.0], false),
    ("RightUpLeg", Some(6), [-1.6, -1.8, 0.9], false),
    ("RightLeg", Some(7), [-2.6, -7.1, 0.0], false),
    ("RightFoot", Some(8), [-2.6, -7.3, 0.0], false),
    ("RightToeBase", Some(9), [0.0, -0.4, 2.1], true),
    ("LowerBack", Some(0), [0.0, 0.0, 0.0], false),
    ("Spine", Some(11), [0.0, 2.1, -0.1], false),
    ("Spine1", Some(12), [0.0, 2.1, 0.0], false),
    ("Neck", Some(13), [0.0, 0.0, 0.0], false),
    ("Neck1", Some(14), [0.0, 1.6, 0.1], false),
    ("Head", Some(15), [0.0, 1.6, -0.1], true),
    ("LeftShoulder", Some(13), [0.0, 0.0, 0.0], false),
    ("LeftArm", Some(17), [3.2, 1.6, 0.0], false),
    ("LeftForeArm", Some(18), [5.3, 0.0, 0.0], false),
    ("LeftHand", Some(19), [3.6, 0.0, 0.0], false),
    ("LeftFingerBase", Some(20), [0.0, 0.0, 0.0], false),
    ("LeftHandIndex1", Some(21), [0.7, 0.0, 0.0], true),
    ("LThumb", Some(20), [0.0, 0.0, 0.0], true),
    ("RightShoulder", Some(13), [0.0, 0.0, 0.0], false),
    ("RightArm", Some(24), [-3.2, 1.6, 0.0], false),
    ("RightForeArm", Some(25), [-5.3, 0.0, 0.0], false),
    ("RightHand", Some(26), [-3.6, 0.0, 0.0], false),
    ("RightFingerBase", Some(27), [0.0, 0.0, 0.0], false),
    ("RightHandIndex1", Some(28), [-0.7, 0.0, 0.0], true),
    ("RThumb", Some(27), [0.0, 0.0, 0.0], true),
];

/// Channels in one frame row.
pub const CHANNELS: usize = 96;

fn depth(index: usize) -> usize {
    let mut depth = 0;
    let mut joint = index;
    while let Some(parent) = JOINTS[joint].1 {
        depth += 1;
        joint = parent;
    }
    depth
}

/// A CMU-style file of about `target_bytes` bytes.
pub fn cmu_style_file(target_bytes: usize) -> Vec<u8> {
    let mut text = String::from("HIERARCHY\n");
    for (index, (name, parent, offset, end_site)) in JOINTS.iter().enumerate() {
        // Close joints until the parent is the innermost open one.
        let tabs = |n: usize| "\t".repeat(n);
        let d = depth(index);
        if index > 0 {
            let previous_depth = depth(index - 1);
            let previous_end = JOINTS[index - 1].3;
            // The previous joint and its ancestors below our depth close here.
            let mut closing = previous_depth + 1;
            if previous_end {
                text.push_str(&format!(
                    "{}End Site\n{}{{\n{}OFFSET 0.0 1.0 0.0\n{}}}\n",
                    tabs(previous_depth + 1),
                    tabs(previous_depth + 1),
                    tabs(previous_depth + 2),
                    tabs(previous_depth + 1)
                ));
            }
            while closing > d {
                closing -= 1;
                text.push_str(&format!("{}}}\n", tabs(closing)));
            }
        }
        let keyword = if parent.is_some() { "JOINT" } else { "ROOT" };
        text.push_str(&format!("{}{keyword} {name}\n{}{{\n", tabs(d), tabs(d)));
        text.push_str(&format!(
            "{}OFFSET {:.6} {:.6} {:.6}\n",
            tabs(d + 1),
            offset[0],
            offset[1],
            offset[2]
        ));
        if parent.is_none() {
            text.push_str(&format!(
                "{}CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n",
                tabs(d + 1)
            ));
        } else {
            text.push_str(&format!(
                "{}CHANNELS 3 Zrotation Yrotation Xrotation\n",
                tabs(d + 1)
            ));
        }
        let _ = end_site;
    }
    let last = JOINTS.len() - 1;
    let last_depth = depth(last);
    let tabs = |n: usize| "\t".repeat(n);
    text.push_str(&format!(
        "{}End Site\n{}{{\n{}OFFSET 0.0 1.0 0.0\n{}}}\n",
        tabs(last_depth + 1),
        tabs(last_depth + 1),
        tabs(last_depth + 2),
        tabs(last_depth + 1)
    ));
    for closing in (0..=last_depth).rev() {
        text.push_str(&format!("{}}}\n", tabs(closing)));
    }
    let mut rows = String::new();
    let mut frame = 0usize;
    let mut seed: u32 = 12345;
    while text.len() + rows.len() < target_bytes {
        for channel in 0..CHANNELS {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let noise = (seed >> 8) as f32 / (1u32 << 24) as f32 - 0.5;
            let phase = frame as f32 * 0.01 + channel as f32;
            let value = 40.0 * phase.sin() + noise;
            if channel > 0 {
                rows.push(' ');
            }
            rows.push_str(&format!("{value:.4}"));
        }
        rows.push('\n');
        frame += 1;
    }
    text.push_str(&format!("MOTION\nFrames: {frame}\nFrame Time: 0.008333\n"));
    text.push_str(&rows);
    text.into_bytes()
}
