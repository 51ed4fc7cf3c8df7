//! The simulated PX4's GNSS error: a first-order Gauss–Markov process per axis (east, north,
//! up), the usual model of a receiver's slowly wandering position error, seeded so a run is
//! repeatable. Zero sigma: an exact position (an RTK fixed solution).

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// How the simulated receiver errs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssNoise {
    /// The horizontal error's standard deviation per axis, metres (0: exact).
    pub sigma_m: f64,
    /// The vertical error's standard deviation, metres.
    pub vertical_sigma_m: f64,
    /// The correlation time, seconds.
    pub tau_s: f64,
    /// The seed.
    pub seed: u64,
}

impl Default for GnssNoise {
    fn default() -> Self {
        Self { sigma_m: 0.0, vertical_sigma_m: 0.0, tau_s: 30.0, seed: 1 }
    }
}

/// The error as it evolves.
#[derive(Debug)]
pub(crate) struct GnssError {
    noise: GnssNoise,
    rng: ChaCha8Rng,
    error: Vector3<f64>,
    last_us: Option<u64>,
}

impl GnssError {
    /// A process started at its stationary distribution.
    pub(crate) fn new(noise: GnssNoise) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(noise.seed);
        let s = Vector3::new(noise.sigma_m, noise.sigma_m, noise.vertical_sigma_m);
        let error = Vector3::new(gauss(&mut rng) * s.x, gauss(&mut rng) * s.y, gauss(&mut rng) * s.z);
        Self { noise, rng, error, last_us: None }
    }

    /// The error (ENU, metres) at `now_us`.
    pub(crate) fn at(&mut self, now_us: u64) -> Vector3<f64> {
        if self.noise.sigma_m <= 0.0 && self.noise.vertical_sigma_m <= 0.0 {
            return Vector3::zeros();
        }
        let dt = self.last_us.map_or(0.0, |t| now_us.saturating_sub(t) as f64 * 1e-6);
        self.last_us = Some(now_us);
        if dt > 0.0 {
            let a = (-dt / self.noise.tau_s.max(1e-3)).exp();
            let k = (1.0 - a * a).sqrt();
            let s = [self.noise.sigma_m, self.noise.sigma_m, self.noise.vertical_sigma_m];
            for (i, sigma) in s.into_iter().enumerate() {
                self.error[i] = a * self.error[i] + k * sigma * gauss(&mut self.rng);
            }
        }
        self.error
    }
}

/// A standard normal sample (Box–Muller).
fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.gen_range(f64::EPSILON..1.0);
    let u2: f64 = rng.gen();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_error_has_its_sigma_and_wanders_slowly() {
        let mut e = GnssError::new(GnssNoise { sigma_m: 0.5, vertical_sigma_m: 1.0, tau_s: 10.0, seed: 7 });
        let samples: Vec<Vector3<f64>> = (0..200_000u64).map(|i| e.at(i * 100_000)).collect();
        let rms = |axis: usize| (samples.iter().map(|v| v[axis] * v[axis]).sum::<f64>() / samples.len() as f64).sqrt();
        assert!((rms(0) - 0.5).abs() < 0.05 && (rms(1) - 0.5).abs() < 0.05, "{} {}", rms(0), rms(1));
        assert!((rms(2) - 1.0).abs() < 0.1, "{}", rms(2));
        // 0.1 s apart, the horizontal error moves about 0.07 m (RMS) against its 0.5 m sigma.
        let steps: Vec<f64> = samples.windows(2).map(|w| (w[1] - w[0]).xy().norm_squared()).collect();
        let step = (steps.iter().sum::<f64>() / steps.len() as f64).sqrt();
        assert!((0.05..0.15).contains(&step), "{step}");
    }

    #[test]
    fn zero_sigma_is_exact() {
        let mut e = GnssError::new(GnssNoise::default());
        assert_eq!(e.at(1_000_000), Vector3::zeros());
    }
}
