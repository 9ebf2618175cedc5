//! What a figure shows, independent of how it is drawn: panels of named
//! time series with their titles and units, and the camera-rate moving
//! average the thesis overlays on its chapter 5 figures.

/// One line on a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Sample times, s (the figure's time axis).
    pub t_s: Vec<f64>,
    /// Values, in the panel's unit.
    pub y: Vec<f64>,
    /// Index into the palette; an overlay shares its source's colour.
    pub colour: usize,
    /// Drawn bold and dark: the camera-rate overlay.
    pub overlay: bool,
}

/// One chart: a title, a y-axis label with its unit, and its lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Caption above the chart.
    pub title: String,
    /// The y-axis label, with its unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
}

/// A whole figure: panels on a grid under one title.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The figure's title.
    pub title: String,
    /// The time axis label, with its unit (shared by every panel).
    pub x_label: String,
    /// Panels, row by row.
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub columns: usize,
}

impl Figure {
    /// Rows of the grid.
    pub fn rows(&self) -> usize {
        self.panels.len().div_ceil(self.columns.max(1))
    }

    /// Lines over all panels.
    #[cfg(test)]
    pub fn series_count(&self) -> usize {
        self.panels.iter().map(|p| p.series.len()).sum()
    }

    /// Adds to every panel, after each series, its camera-rate average
    /// (see [`camera_average`]), in the same colour, drawn as an overlay.
    pub fn with_camera_average(mut self, frame_period_s: f64) -> Self {
        for panel in &mut self.panels {
            let mut out = Vec::with_capacity(2 * panel.series.len());
            for s in panel.series.drain(..) {
                let (t_s, y) = camera_average(&s.t_s, &s.y, frame_period_s);
                let avg = Series {
                    name: format!("{} ({:.0} Hz avg)", s.name, 1.0 / frame_period_s),
                    t_s,
                    y,
                    colour: s.colour,
                    overlay: true,
                };
                out.push(s);
                if !avg.t_s.is_empty() {
                    out.push(avg);
                }
            }
            panel.series = out;
        }
        self
    }
}

/// The thesis' "how it would look with a 100 Hz camera" (section 5.2): the
/// samples averaged over consecutive frames of `frame_period_s` (10 of the
/// 1 kHz samples at 100 Hz), one value per frame at the frame's mean time.
/// Frames are counted from the first sample, so any input rate works; a
/// non-finite value leaves its frame out rather than poisoning it.
pub fn camera_average(t_s: &[f64], y: &[f64], frame_period_s: f64) -> (Vec<f64>, Vec<f64>) {
    let (mut out_t, mut out_y) = (Vec::new(), Vec::new());
    let Some(&t0) = t_s.first() else {
        return (out_t, out_y);
    };
    if !(frame_period_s.is_finite() && frame_period_s > 0.0) {
        return (out_t, out_y);
    }
    let mut frame = i64::MIN;
    let (mut st, mut sy, mut n) = (0.0, 0.0, 0usize);
    let mut flush = |st: f64, sy: f64, n: usize| {
        if n > 0 {
            out_t.push(st / n as f64);
            out_y.push(sy / n as f64);
        }
    };
    for (&t, &v) in t_s.iter().zip(y) {
        if !(t.is_finite() && v.is_finite()) {
            continue;
        }
        let k = ((t - t0) / frame_period_s).floor() as i64;
        if k != frame {
            flush(st, sy, n);
            (st, sy, n) = (0.0, 0.0, 0);
            frame = k;
        }
        st += t;
        sy += v;
        n += 1;
    }
    flush(st, sy, n);
    (out_t, out_y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn average_of_a_ramp_is_the_ramp_at_frame_centres() {
        // 1 kHz ramp over 50 ms: five 10 ms frames of ten samples each
        let t: Vec<f64> = (0..50).map(|k| k as f64 * 1e-3).collect();
        let y: Vec<f64> = t.iter().map(|t| 3.0 * t + 1.0).collect();
        let (ft, fy) = camera_average(&t, &y, 0.01);
        assert_eq!(ft.len(), 5);
        for (k, (a, b)) in ft.iter().zip(&fy).enumerate() {
            assert!((a - (k as f64 * 0.01 + 0.0045)).abs() < 1e-12, "{a}");
            assert!((b - (3.0 * a + 1.0)).abs() < 1e-12);
        }
    }

    #[test]
    fn average_removes_a_1_khz_alternation_and_skips_nan() {
        let t: Vec<f64> = (0..100).map(|k| k as f64 * 1e-3).collect();
        let mut y: Vec<f64> = (0..100)
            .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        y[13] = f64::NAN;
        let (_, fy) = camera_average(&t, &y, 0.01);
        assert_eq!(fy.len(), 10);
        for (k, v) in fy.iter().enumerate() {
            if k == 1 {
                // frame 1 lost one -1 sample: (5 - 4) / 9
                assert!((v - 1.0 / 9.0).abs() < 1e-12, "{v}");
            } else {
                assert!(v.abs() < 1e-12, "{v}");
            }
        }
        assert_eq!(camera_average(&[], &[], 0.01).0.len(), 0);
        assert_eq!(camera_average(&t, &y, 0.0).0.len(), 0);
    }

    #[test]
    fn overlay_follows_each_series_in_its_colour() {
        let t: Vec<f64> = (0..30).map(|k| k as f64 * 1e-3).collect();
        let line = |name: &str, colour| Series {
            name: name.into(),
            t_s: t.clone(),
            y: vec![1.0; 30],
            colour,
            overlay: false,
        };
        let f = Figure {
            title: "f".into(),
            x_label: "t".into(),
            panels: vec![Panel {
                title: "p".into(),
                y_label: "y".into(),
                series: vec![line("a", 0), line("b", 1)],
            }],
            columns: 1,
        }
        .with_camera_average(0.01);
        let s = &f.panels[0].series;
        assert_eq!(f.series_count(), 4);
        assert_eq!(s[1].name, "a (100 Hz avg)");
        assert!(s[1].overlay && !s[2].overlay);
        assert_eq!((s[1].colour, s[3].colour), (0, 1));
        assert_eq!(s[1].t_s.len(), 3);
    }
}
