//! The denoiser: Intel Open Image Denoise 2.5 (Áfra et al., "Intel Open Image Denoise",
//! <https://www.openimagedenoise.org>), its `RT` filter for Monte Carlo path-traced images,
//! on the CPU, guided by an albedo and a normal image.
//!
//! The guides ([`crate::integrator::radiance`]) are averaged over the pixel's samples like
//! the colour. The normal is the first hit's shading normal, so the water's outline and its
//! curvature stay sharp. The albedo follows OIDN's advice for delta surfaces, the albedo of
//! the first diffuse surface seen through them: the checker of the floor or the backdrop
//! (the backlight's radiance, the sky's) reached by the transmitted branch, times the
//! water's transmittance, so the refracted checker's edges are kept; where that view
//! crosses more than two water surfaces (a thin film's faces) it changes within a pixel,
//! and the guide is white, the water's own, as it is for a delta surface seen on its own.
//! The filter is told nothing of the guides' noise (OIDN's `cleanAux` is off): neither
//! depends on a random choice, but the network for clean guides is OIDN's large one at
//! `high` quality, 2.3 times the time for no less error here (`pipeline bench render
//! --error`).
//!
//! The filter is called through OIDN's C API ([`oidn::sys`]), once committed and kept for
//! every frame of the film's size: the crate's builder commits a new filter for every image.

use std::ffi::CStr;
use std::os::raw::c_char;
use std::sync::Mutex;

use glam::Vec3;
use oidn::sys;
use serde::{Deserialize, Serialize};

use crate::RenderError;

/// The filter's quality (OIDN's `quality` parameter).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quality {
    High,
    Balanced,
    Fast,
}

impl Quality {
    fn oidn(self) -> sys::OIDNQuality {
        match self {
            Quality::High => sys::OIDNQuality_OIDN_QUALITY_HIGH,
            Quality::Balanced => sys::OIDNQuality_OIDN_QUALITY_BALANCED,
            Quality::Fast => sys::OIDNQuality_OIDN_QUALITY_FAST,
        }
    }
}

/// The pixel layout the filter's FLOAT3 images have: three packed f32s.
const _: () = assert!(std::mem::size_of::<Vec3>() == 12);

/// The largest side (px) of an image the denoiser takes: Open Image Denoise 2.5 refuses a
/// wider or taller one ("image size is too large"), whatever its area.
pub const MAX_SIDE: u32 = 65_536;

/// The CPU device and the filter last committed on it, kept for the next image: committing
/// a filter builds its network for the image's size (a good part of its first run), and a
/// film's frames all share one size. The filter reads and writes its own buffers, into
/// which each image is copied; a new size or quality commits a new filter.
struct Denoiser {
    device: sys::OIDNDevice,
    filter: Option<Filter>,
}

/// A committed `RT` filter for images of `width x height` at `quality`, and its color,
/// albedo, normal and output buffers (3 floats a pixel each).
struct Filter {
    handle: sys::OIDNFilter,
    buffers: [sys::OIDNBuffer; 4],
    size: (u32, u32),
    quality: Quality,
}

// SAFETY: OIDN's device and filter handles may be used from any thread, one call at a
// time; the mutex below serialises every call.
unsafe impl Send for Denoiser {}

/// The process's denoiser, made at its first use (the device loads its module and starts
/// its threads); `Err` says why no CPU device could be made.
static DENOISER: Mutex<Option<Result<Denoiser, String>>> = Mutex::new(None);

/// The device's pending error, if any, as a message.
fn device_error(device: sys::OIDNDevice) -> Result<(), String> {
    let mut msg: *const c_char = std::ptr::null();
    // SAFETY: `device` is a live device; OIDN leaves `msg` null or points it at a string it
    // keeps until the next call on the device.
    let code = unsafe { sys::oidnGetDeviceError(device, &mut msg) };
    if code == sys::OIDNError_OIDN_ERROR_NONE {
        return Ok(());
    }
    let text = if msg.is_null() { String::new() } else { unsafe { CStr::from_ptr(msg) }.to_string_lossy().into_owned() };
    Err(format!("error {code}: {text}"))
}

impl Denoiser {
    fn new() -> Result<Self, String> {
        // SAFETY: plain constructor calls; a null device is reported, not used.
        let device = unsafe { sys::oidnNewDevice(sys::OIDNDeviceType_OIDN_DEVICE_TYPE_CPU) };
        if device.is_null() {
            return Err("no CPU device; run scripts/setup.sh to install Open Image Denoise".into());
        }
        unsafe { sys::oidnCommitDevice(device) };
        device_error(device).map_err(|e| format!("no CPU device ({e}); run scripts/setup.sh to install Open Image Denoise"))?;
        Ok(Self { device, filter: None })
    }

    /// The filter for `size` and `quality`: the kept one, or a new one committed.
    fn filter(&mut self, size: (u32, u32), quality: Quality) -> Result<&Filter, String> {
        if self.filter.as_ref().is_some_and(|f| f.size != size || f.quality != quality) {
            // SAFETY: the old filter and its buffers are not used again.
            let old = self.filter.take().expect("checked above");
            unsafe { old.release() };
        }
        if self.filter.is_none() {
            self.filter = Some(self.commit(size, quality)?);
        }
        Ok(self.filter.as_ref().expect("made above"))
    }

    /// A new `RT` filter: HDR colour (its scale found by the filter), guided by albedo and
    /// normal images.
    fn commit(&self, (w, h): (u32, u32), quality: Quality) -> Result<Filter, String> {
        let bytes = w as usize * h as usize * 3 * std::mem::size_of::<f32>();
        let d = self.device;
        // SAFETY: every handle is made on the live device and checked before the filter runs.
        unsafe {
            let handle = sys::oidnNewFilter(d, c"RT".as_ptr());
            let buffers = [0; 4].map(|_| sys::oidnNewBuffer(d, bytes));
            let filter = Filter { handle, buffers, size: (w, h), quality };
            if let Err(e) = device_error(d) {
                filter.release();
                return Err(e);
            }
            for (name, buffer) in [c"color", c"albedo", c"normal", c"output"].iter().zip(buffers) {
                sys::oidnSetFilterImage(handle, name.as_ptr(), buffer, sys::OIDNFormat_OIDN_FORMAT_FLOAT3, w as usize, h as usize, 0, 0, 0);
            }
            sys::oidnSetFilterBool(handle, c"hdr".as_ptr(), true);
            sys::oidnSetFilterInt(handle, c"quality".as_ptr(), quality.oidn());
            sys::oidnCommitFilter(handle);
            if let Err(e) = device_error(d) {
                filter.release();
                return Err(e);
            }
            Ok(filter)
        }
    }
}

impl Filter {
    /// Releases the filter and its buffers.
    ///
    /// # Safety
    /// Neither is used again.
    unsafe fn release(self) {
        unsafe {
            sys::oidnReleaseFilter(self.handle);
            for b in self.buffers {
                sys::oidnReleaseBuffer(b);
            }
        }
    }
}

/// Denoises `color` (linear HDR radiance, `w x h`, row-major) in place, guided by `albedo`
/// and `normal` of the same size; an image with a side over [`MAX_SIDE`] is refused.
pub fn denoise(color: &mut [Vec3], albedo: &[Vec3], normal: &[Vec3], w: u32, h: u32, quality: Quality) -> Result<(), RenderError> {
    let err = RenderError::Denoise;
    let n = w as usize * h as usize;
    assert!(color.len() == n && albedo.len() == n && normal.len() == n, "denoise: images of {} / {} / {} pixels for {w} x {h}", color.len(), albedo.len(), normal.len());
    if w > MAX_SIDE || h > MAX_SIDE {
        return Err(err(format!("image size is too large: {w} x {h} px, the largest side Open Image Denoise takes is {MAX_SIDE} px")));
    }
    let mut guard = DENOISER.lock().unwrap_or_else(|e| e.into_inner());
    let denoiser = guard.get_or_insert_with(Denoiser::new).as_mut().map_err(|e| err(e.clone()))?;
    let device = denoiser.device;
    let filter = denoiser.filter((w, h), quality).map_err(err)?;
    let bytes = n * std::mem::size_of::<Vec3>();
    // SAFETY: each buffer holds `bytes` (made for this size); `Vec3` is three packed f32s
    // (glam's `Vec3` is `repr(C)`, 12 bytes), the FLOAT3 layout the filter reads and writes.
    unsafe {
        for (buffer, image) in filter.buffers.iter().zip([&*color, albedo, normal]) {
            sys::oidnWriteBuffer(*buffer, 0, bytes, image.as_ptr().cast());
        }
        sys::oidnExecuteFilter(filter.handle);
        device_error(device).map_err(err)?;
        sys::oidnReadBuffer(filter.buffers[3], 0, bytes, color.as_mut_ptr().cast());
    }
    device_error(device).map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat grey image with white noise, a flat albedo and one normal: the denoiser must
    /// bring it much closer to the grey than the noise was.
    #[test]
    fn removes_white_noise_on_a_flat_image() {
        let (w, h) = (64u32, 48u32);
        let mut s = 7u64;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f32 / (1u64 << 53) as f32
        };
        let mut img: Vec<Vec3> = (0..w * h).map(|_| Vec3::splat(0.5) + (Vec3::new(rnd(), rnd(), rnd()) - 0.5) * 0.4).collect();
        let rms = |v: &[Vec3]| (v.iter().map(|p| (*p - Vec3::splat(0.5)).length_squared()).sum::<f32>() / v.len() as f32).sqrt();
        let before = rms(&img);
        let albedo = vec![Vec3::splat(0.5); img.len()];
        let normal = vec![Vec3::Z; img.len()];
        denoise(&mut img, &albedo, &normal, w, h, Quality::High).unwrap();
        let after = rms(&img);
        assert!(after < 0.25 * before, "rms {before} -> {after}");
    }

    /// [`MAX_SIDE`] is the library's: a line of that many pixels is denoised, one more is
    /// refused, across or down.
    #[test]
    fn max_side_is_the_denoisers_limit() {
        let run = |w: u32, h: u32| {
            let n = (w * h) as usize;
            let mut c = vec![Vec3::splat(0.5); n];
            denoise(&mut c, &vec![Vec3::splat(0.5); n], &vec![Vec3::Z; n], w, h, Quality::Fast)
        };
        assert!(run(MAX_SIDE, 1).is_ok() && run(1, MAX_SIDE).is_ok());
        for (w, h) in [(MAX_SIDE + 1, 1), (1, MAX_SIDE + 1)] {
            let e = run(w, h).unwrap_err().to_string();
            assert!(e.contains("too large"), "{w} x {h}: {e}");
        }
    }
}
