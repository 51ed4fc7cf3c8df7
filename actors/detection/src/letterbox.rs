//! Letterbox geometry: a frame scaled by one gain into a square model input, the padding
//! split on both sides, and the inverse mapping back to frame pixels.
//!
//! The numbers are ultralytics' (`LetterBox` with `auto = False`, `center = True`), so a
//! model exported from it sees the same input: gain `r = min(S / h, S / w)`, unpadded size
//! `round(w r) x round(h r)`, padding `(S - size) / 2` on each side, the odd pixel on the
//! right / bottom (`round(d / 2 - 0.1)` before, `round(d / 2 + 0.1)` after).

/// Where a frame lands in the model input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Letterbox {
    /// Frame pixels.
    pub frame: (u32, u32),
    /// Model input edge, pixels (the input is `size x size`).
    pub size: u32,
    /// Frame pixel → input pixel scale (the same for both axes).
    pub gain: f64,
    /// The scaled frame's size in the input, pixels.
    pub scaled: (u32, u32),
    /// Padding before the scaled frame (left, top), pixels.
    pub pad: (u32, u32),
}

/// Round half away from zero, as Python's `round` does for these (never exactly .5) values.
fn round(x: f64) -> f64 {
    x.round()
}

impl Letterbox {
    /// The letterbox of a `width x height` frame into a `size x size` input. `None` for an
    /// empty frame or input.
    pub fn new(width: u32, height: u32, size: u32) -> Option<Self> {
        if width == 0 || height == 0 || size == 0 {
            return None;
        }
        let s = f64::from(size);
        let gain = (s / f64::from(height)).min(s / f64::from(width));
        let sw = (round(f64::from(width) * gain) as u32).clamp(1, size);
        let sh = (round(f64::from(height) * gain) as u32).clamp(1, size);
        let dw = f64::from(size - sw) / 2.0;
        let dh = f64::from(size - sh) / 2.0;
        let left = round(dw - 0.1).max(0.0) as u32;
        let top = round(dh - 0.1).max(0.0) as u32;
        Some(Self { frame: (width, height), size, gain, scaled: (sw, sh), pad: (left, top) })
    }

    /// An input pixel coordinate (x, y) as a frame pixel coordinate, unclipped.
    pub fn to_frame(&self, x: f64, y: f64) -> (f64, f64) {
        ((x - f64::from(self.pad.0)) / self.gain, (y - f64::from(self.pad.1)) / self.gain)
    }

    /// A frame pixel coordinate as an input pixel coordinate.
    pub fn to_input(&self, x: f64, y: f64) -> (f64, f64) {
        (x * self.gain + f64::from(self.pad.0), y * self.gain + f64::from(self.pad.1))
    }

    /// An input-pixel box (x1, y1, x2, y2) in frame pixels, clipped to the frame.
    pub fn box_to_frame(&self, b: [f32; 4]) -> [f32; 4] {
        let (w, h) = (f64::from(self.frame.0), f64::from(self.frame.1));
        let (x1, y1) = self.to_frame(f64::from(b[0]), f64::from(b[1]));
        let (x2, y2) = self.to_frame(f64::from(b[2]), f64::from(b[3]));
        [x1.clamp(0.0, w) as f32, y1.clamp(0.0, h) as f32, x2.clamp(0.0, w) as f32, y2.clamp(0.0, h) as f32]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn landscape_portrait_and_square() {
        let l = Letterbox::new(1920, 1080, 640).unwrap();
        assert_eq!((l.scaled, l.pad), ((640, 360), (0, 140)));
        let p = Letterbox::new(1080, 1920, 640).unwrap();
        assert_eq!((p.scaled, p.pad), ((360, 640), (140, 0)));
        let s = Letterbox::new(800, 800, 640).unwrap();
        assert_eq!((s.scaled, s.pad), ((640, 640), (0, 0)));
        // An odd padding puts the extra pixel after the frame, as ultralytics does.
        let odd = Letterbox::new(641, 480, 640).unwrap();
        assert_eq!(odd.scaled, (640, 479));
        assert_eq!(odd.pad, (0, 80));
        assert_eq!(odd.size - odd.scaled.1 - odd.pad.1, 81);
        assert!(Letterbox::new(0, 10, 640).is_none());
    }

    #[test]
    fn the_inverse_undoes_the_forward_mapping() {
        for (w, h) in [(1920, 1080), (1080, 1920), (640, 640), (333, 777), (4000, 3000), (100, 50)] {
            let l = Letterbox::new(w, h, 640).unwrap();
            for (x, y) in [(0.0, 0.0), (f64::from(w), f64::from(h)), (12.5, 7.25), (f64::from(w) / 3.0, 1.0)] {
                let (ix, iy) = l.to_input(x, y);
                let (fx, fy) = l.to_frame(ix, iy);
                assert!((fx - x).abs() < 1e-9 && (fy - y).abs() < 1e-9, "{w}x{h}: ({x}, {y})");
            }
            // The frame's corners land on the scaled region's corners (within the rounding).
            let (x0, y0) = l.to_input(0.0, 0.0);
            let (x1, y1) = l.to_input(f64::from(w), f64::from(h));
            assert_eq!((x0, y0), (f64::from(l.pad.0), f64::from(l.pad.1)));
            assert!((x1 - x0 - f64::from(l.scaled.0)).abs() <= 0.5 && (y1 - y0 - f64::from(l.scaled.1)).abs() <= 0.5);
            let b = l.box_to_frame([-5.0, -5.0, 700.0, 700.0]);
            assert_eq!(b, [0.0, 0.0, w as f32, h as f32], "boxes are clipped to the frame");
        }
    }
}
