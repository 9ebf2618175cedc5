//! The adapter from calibration's output ([`NodeStream`]) to the filter and smoother:
//! one [`Sample`] per stream sample, the time step from the node clock (so lost
//! records lengthen the step instead of shifting time), and the heading input the
//! settings ask for.

use core::ops::Range;

use inkine_calib::NodeStream;
use inkine_frames::Orientation;

use super::{HeadingInput, HeadingSource, OrientationFilter, Sample, Settings, smooth};

/// Nominal step of the 1 kHz stream, used for the first sample, s.
const STREAM_DT_S: f64 = 0.001;

/// The stream's samples `range` as filter samples, with the heading input of
/// `heading_source` (magnetometer, compass orientation, or none).
pub fn samples_from_stream(
    stream: &NodeStream,
    range: Range<usize>,
    heading_source: HeadingSource,
) -> Vec<Sample> {
    let range = range.start.min(stream.samples.len())..range.end.min(stream.samples.len());
    let mut prev_ms: Option<u64> = None;
    stream.samples[range]
        .iter()
        .map(|s| {
            let dt_s = match prev_ms {
                Some(p) if s.time_ms > p => (s.time_ms - p) as f64 * 1e-3,
                _ => STREAM_DT_S,
            };
            prev_ms = Some(s.time_ms);
            let heading = match heading_source {
                HeadingSource::Magnetometer => {
                    s.magnetic_field_node_ut.map(HeadingInput::Magnetometer)
                }
                HeadingSource::Compass => s.compass_orientation.map(HeadingInput::Compass),
                HeadingSource::None => None,
            };
            Sample {
                gyro_rad_s: s.angular_rate_rad_s,
                acc_m_s2: Some(s.specific_force_m_s2),
                heading,
                dt_s,
            }
        })
        .collect()
}

/// The online filter over the whole stream: one orientation per sample.
pub fn filter_stream(settings: &Settings, stream: &NodeStream) -> Vec<Orientation> {
    let mut f = OrientationFilter::new(*settings);
    samples_from_stream(stream, 0..stream.samples.len(), settings.heading_source)
        .iter()
        .map(|s| {
            f.update(
                &s.gyro_rad_s,
                s.acc_m_s2.as_ref(),
                s.heading.as_ref(),
                s.dt_s,
            );
            f.orientation()
        })
        .collect()
}

/// The forward-backward smoother over samples `range` of the stream (include the rest
/// before and after the gesture).
pub fn smooth_stream(
    settings: &Settings,
    stream: &NodeStream,
    range: Range<usize>,
) -> Vec<Orientation> {
    smooth(
        settings,
        &samples_from_stream(stream, range, settings.heading_source),
    )
}
