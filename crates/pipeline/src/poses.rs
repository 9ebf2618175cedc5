//! The segment poses `fuse` stores for the exports: each segment's
//! orientation and both joint centres at every fused sample.

use inkine_fusion::kinetics::FusionOutput;
use inkine_fusion::skeleton::{JointKind, Skeleton};
use inkine_store::{SegmentPose, SegmentPoseSeries};

/// The first `n` samples of every segment of `out`, in chain order, on the
/// base-station times `grid_base_s`. A segment's proximal joint centre is
/// its frame's origin; the distal one is the model's distal joint carried
/// by the segment's orientation.
pub fn segment_poses(
    skeleton: &Skeleton,
    out: &FusionOutput,
    grid_base_s: &[f64],
    n: usize,
) -> Vec<SegmentPoseSeries> {
    let mut series = Vec::with_capacity(out.segments.len());
    for (model, seg) in skeleton.segments.iter().zip(&out.segments) {
        let Some(joint) = out.joint(JointKind::proximal_to(model.kind)) else {
            continue;
        };
        let len = n
            .min(seg.orientation.len())
            .min(joint.centre_world_m.len())
            .min(grid_base_s.len());
        let samples = (0..len)
            .map(|k| {
                let q = seg.orientation[k];
                let proximal = joint.centre_world_m[k];
                let distal = proximal + q * model.distal_joint_m;
                SegmentPose {
                    sample_index: k as u32,
                    base_time_s: grid_base_s[k],
                    orientation_wxyz: [q.w, q.i, q.j, q.k],
                    proximal_world_m: proximal.into(),
                    distal_world_m: distal.into(),
                }
            })
            .collect();
        series.push(SegmentPoseSeries {
            segment: model.kind.name().to_string(),
            samples,
        });
    }
    series
}
