//! A V4L2 capture device through raw ioctls (`libc`; no system library), for `camera.kind =
//! "v4l2"` (cargo feature `v4l2`): YUYV 4:2:2 at the camera model's 752 × 480, memory-mapped
//! streaming with [`BUFFERS`] buffers, a non-blocking dequeue once per tick.
//!
//! The kernel's structures are handled as byte arrays at the offsets of `<linux/videodev2.h>` on
//! 64-bit Linux (`v4l2_capability` 104 bytes, `v4l2_format` 208, `v4l2_requestbuffers` 20,
//! `v4l2_buffer` 88), so no layout is guessed by a compiler.
//!
//! Guarantees: every ioctl's failure is an error that names the device and the step; a device
//! that is not a streaming capture device, or that will not give YUYV 752 × 480, is refused at
//! open; [`Device::next_frame`] never blocks and copies a captured buffer row by row (the
//! driver's line stride may be wider than the image) into the caller's frame, never reading past
//! the mapped buffer; buffers are unmapped and streaming stopped on drop.
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::ffi::CString;
use std::os::unix::ffi::OsStrExt;
use std::path::Path;

use nbh_vision::frame::Frame;

/// Buffers the driver fills in turn.
pub const BUFFERS: u32 = 4;

const fn ioc(dir: u32, nr: u32, size: usize) -> libc::c_ulong {
    ((dir << 30) | ((size as u32) << 16) | ((b'V' as u32) << 8) | nr) as libc::c_ulong
}
const READ: u32 = 2;
const WRITE: u32 = 1;
const CAPABILITY: usize = 104;
const FORMAT: usize = 208;
const REQUEST: usize = 20;
const BUFFER: usize = 88;
const VIDIOC_QUERYCAP: libc::c_ulong = ioc(READ, 0, CAPABILITY);
const VIDIOC_S_FMT: libc::c_ulong = ioc(READ | WRITE, 5, FORMAT);
const VIDIOC_REQBUFS: libc::c_ulong = ioc(READ | WRITE, 8, REQUEST);
const VIDIOC_QUERYBUF: libc::c_ulong = ioc(READ | WRITE, 9, BUFFER);
const VIDIOC_QBUF: libc::c_ulong = ioc(READ | WRITE, 15, BUFFER);
const VIDIOC_DQBUF: libc::c_ulong = ioc(READ | WRITE, 17, BUFFER);
const VIDIOC_STREAMON: libc::c_ulong = ioc(WRITE, 18, 4);
const VIDIOC_STREAMOFF: libc::c_ulong = ioc(WRITE, 19, 4);

const CAP_VIDEO_CAPTURE: u32 = 0x1;
const CAP_STREAMING: u32 = 0x0400_0000;
const CAP_DEVICE_CAPS: u32 = 0x8000_0000;
const BUF_TYPE_VIDEO_CAPTURE: u32 = 1;
const MEMORY_MMAP: u32 = 1;
const FIELD_NONE: u32 = 1;
const PIX_FMT_YUYV: u32 = u32::from_le_bytes(*b"YUYV");

/// A kernel structure as bytes, aligned as the kernel's are.
#[repr(C, align(8))]
struct Raw<const N: usize>([u8; N]);

impl<const N: usize> Raw<N> {
    fn zeroed() -> Self {
        Raw([0; N])
    }
    fn u32(&self, at: usize) -> u32 {
        u32::from_le_bytes([self.0[at], self.0[at + 1], self.0[at + 2], self.0[at + 3]])
    }
    fn set_u32(&mut self, at: usize, value: u32) {
        self.0[at..at + 4].copy_from_slice(&value.to_le_bytes());
    }
}

/// One memory-mapped buffer.
struct Mapped {
    ptr: *mut libc::c_void,
    len: usize,
}

/// An open, streaming capture device.
pub struct Device {
    fd: libc::c_int,
    name: String,
    buffers: Vec<Mapped>,
    width: usize,
    height: usize,
    stride: usize,
}

fn ioctl<const N: usize>(fd: libc::c_int, request: libc::c_ulong, arg: &mut Raw<N>) -> std::io::Result<()> {
    loop {
        // SAFETY: `arg` is a live, writable buffer of the size the request encodes.
        let rc = unsafe { libc::ioctl(fd, request as _, arg.0.as_mut_ptr()) };
        if rc != -1 {
            return Ok(());
        }
        let e = std::io::Error::last_os_error();
        if e.kind() != std::io::ErrorKind::Interrupted {
            return Err(e);
        }
    }
}

impl Device {
    /// Opens `path` for YUYV frames of `width` × `height` and starts streaming.
    pub fn open(path: &Path, width: u32, height: u32) -> Result<Device, String> {
        let name = path.display().to_string();
        let c = CString::new(path.as_os_str().as_bytes())
            .map_err(|_| format!("`camera.device` = \"{name}\" has a NUL byte"))?;
        // SAFETY: a valid C string; the descriptor is owned by the `Device` from here on.
        let fd = unsafe { libc::open(c.as_ptr(), libc::O_RDWR | libc::O_NONBLOCK | libc::O_CLOEXEC) };
        if fd < 0 {
            return Err(format!("cannot open the camera {name}: {}", std::io::Error::last_os_error()));
        }
        let mut device =
            Device { fd, name, buffers: Vec::new(), width: width as usize, height: height as usize, stride: 0 };
        device.start(width, height)?;
        Ok(device)
    }

    fn fail(&self, step: &str, e: std::io::Error) -> String {
        format!("camera {}: {step}: {e}", self.name)
    }

    fn start(&mut self, width: u32, height: u32) -> Result<(), String> {
        let mut cap = Raw::<CAPABILITY>::zeroed();
        ioctl(self.fd, VIDIOC_QUERYCAP, &mut cap)
            .map_err(|e| self.fail("not a V4L2 device (VIDIOC_QUERYCAP failed)", e))?;
        let caps = cap.u32(84);
        let caps = if caps & CAP_DEVICE_CAPS != 0 { cap.u32(88) } else { caps };
        if caps & CAP_VIDEO_CAPTURE == 0 || caps & CAP_STREAMING == 0 {
            return Err(format!("camera {}: not a streaming video capture device (capabilities {caps:#x})", self.name));
        }
        let mut format = Raw::<FORMAT>::zeroed();
        format.set_u32(0, BUF_TYPE_VIDEO_CAPTURE);
        // v4l2_pix_format at offset 8 (the union is 8-aligned): width, height, pixelformat, field.
        format.set_u32(8, width);
        format.set_u32(12, height);
        format.set_u32(16, PIX_FMT_YUYV);
        format.set_u32(20, FIELD_NONE);
        ioctl(self.fd, VIDIOC_S_FMT, &mut format).map_err(|e| self.fail("setting YUYV format", e))?;
        let (w, h, pixel) = (format.u32(8), format.u32(12), format.u32(16));
        if (w, h, pixel) != (width, height, PIX_FMT_YUYV) {
            return Err(format!(
                "camera {}: the device gives {w} × {h} {:?}; the camera model needs YUYV {width} × {height}",
                self.name,
                String::from_utf8_lossy(&pixel.to_le_bytes())
            ));
        }
        self.stride = (format.u32(24) as usize).max(2 * self.width);
        let mut request = Raw::<REQUEST>::zeroed();
        request.set_u32(0, BUFFERS);
        request.set_u32(4, BUF_TYPE_VIDEO_CAPTURE);
        request.set_u32(8, MEMORY_MMAP);
        ioctl(self.fd, VIDIOC_REQBUFS, &mut request).map_err(|e| self.fail("requesting buffers", e))?;
        for index in 0..request.u32(0) {
            let mut buffer = Self::buffer(index);
            ioctl(self.fd, VIDIOC_QUERYBUF, &mut buffer).map_err(|e| self.fail("querying a buffer", e))?;
            let (offset, len) = (buffer.u32(64), buffer.u32(72) as usize);
            // SAFETY: maps the driver's buffer `index` at the offset and length it gave.
            let ptr = unsafe {
                libc::mmap(std::ptr::null_mut(), len, libc::PROT_READ, libc::MAP_SHARED, self.fd, offset as libc::off_t)
            };
            if ptr == libc::MAP_FAILED {
                return Err(self.fail("mapping a buffer", std::io::Error::last_os_error()));
            }
            self.buffers.push(Mapped { ptr, len });
            ioctl(self.fd, VIDIOC_QBUF, &mut buffer).map_err(|e| self.fail("queueing a buffer", e))?;
        }
        let mut kind = Raw::<4>::zeroed();
        kind.set_u32(0, BUF_TYPE_VIDEO_CAPTURE);
        ioctl(self.fd, VIDIOC_STREAMON, &mut kind).map_err(|e| self.fail("starting the stream", e))
    }

    /// A `v4l2_buffer` asking for buffer `index` (type, memory set).
    fn buffer(index: u32) -> Raw<BUFFER> {
        let mut b = Raw::<BUFFER>::zeroed();
        b.set_u32(0, index);
        b.set_u32(4, BUF_TYPE_VIDEO_CAPTURE);
        // `memory` follows index, type, bytesused, flags, field, timestamp (16) and timecode (16).
        b.set_u32(60, MEMORY_MMAP);
        b
    }

    /// Copies the newest captured frame into `frame`: `Ok(false)` when none is ready.
    pub fn next_frame(&mut self, frame: &mut Frame) -> Result<bool, String> {
        let mut buffer = Self::buffer(0);
        match ioctl(self.fd, VIDIOC_DQBUF, &mut buffer) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => return Ok(false),
            Err(e) => return Err(self.fail("taking a frame", e)),
        }
        let (index, used) = (buffer.u32(0) as usize, buffer.u32(8) as usize);
        let copied = match self.buffers.get(index) {
            Some(m) => {
                // SAFETY: the mapping is `m.len` bytes and stays mapped while `self` lives; the
                // driver does not write a buffer between DQBUF and the QBUF below.
                let bytes = unsafe { std::slice::from_raw_parts(m.ptr as *const u8, m.len) };
                copy_rows(&bytes[..used.min(m.len)], self.stride, self.width, self.height, frame)
            }
            None => Err(format!("the driver returned buffer {index} of {}", self.buffers.len())),
        };
        ioctl(self.fd, VIDIOC_QBUF, &mut buffer).map_err(|e| self.fail("giving a buffer back", e))?;
        copied.map(|()| true).map_err(|e| format!("camera {}: {e}", self.name))
    }
}

/// Copies a YUYV image of `width` × `height` whose rows are `stride` bytes apart into `frame`
/// (of that size); refuses a buffer too short for it.
pub fn copy_rows(bytes: &[u8], stride: usize, width: usize, height: usize, frame: &mut Frame) -> Result<(), String> {
    let row = 2 * width;
    if frame.width() != width || frame.height() != height {
        return Err(format!("a frame of {} × {} for an image of {width} × {height}", frame.width(), frame.height()));
    }
    if stride < row || bytes.len() < stride * (height - 1) + row {
        return Err(format!("a buffer of {} bytes (stride {stride}) for a {width} × {height} YUYV image", bytes.len()));
    }
    for (y, out) in frame.data_mut().chunks_exact_mut(row).enumerate() {
        out.copy_from_slice(&bytes[y * stride..y * stride + row]);
    }
    Ok(())
}

impl Drop for Device {
    fn drop(&mut self) {
        let mut kind = Raw::<4>::zeroed();
        kind.set_u32(0, BUF_TYPE_VIDEO_CAPTURE);
        let _ = ioctl(self.fd, VIDIOC_STREAMOFF, &mut kind);
        for m in &self.buffers {
            // SAFETY: each mapping was made by `mmap` with this length and is unmapped once.
            unsafe { libc::munmap(m.ptr, m.len) };
        }
        // SAFETY: the descriptor is ours and closed once.
        unsafe { libc::close(self.fd) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ioctl_numbers_are_those_of_videodev2() {
        // From <linux/videodev2.h> on x86-64 and aarch64.
        assert_eq!(VIDIOC_QUERYCAP, 0x8068_5600);
        assert_eq!(VIDIOC_S_FMT, 0xc0d0_5605);
        assert_eq!(VIDIOC_REQBUFS, 0xc014_5608);
        assert_eq!(VIDIOC_QUERYBUF, 0xc058_5609);
        assert_eq!(VIDIOC_QBUF, 0xc058_560f);
        assert_eq!(VIDIOC_DQBUF, 0xc058_5611);
        assert_eq!(VIDIOC_STREAMON, 0x4004_5612);
    }

    #[test]
    fn a_missing_device_and_a_file_that_is_no_camera_are_refused_by_name() {
        let e = Device::open(Path::new("/dev/nbh-no-such-camera"), 752, 480).err().expect("refused");
        assert!(e.contains("cannot open the camera /dev/nbh-no-such-camera") && e.contains("No such file"), "{e}");
        let e = Device::open(Path::new("/dev/null"), 752, 480).err().expect("refused");
        assert!(e.contains("/dev/null: not a V4L2 device"), "{e}");
    }

    #[test]
    fn captured_rows_are_copied_without_the_drivers_padding() {
        let (w, h, stride) = (4, 3, 12);
        let mut bytes = vec![0xEE; stride * h];
        for y in 0..h {
            for x in 0..2 * w {
                bytes[y * stride + x] = (10 * y + x) as u8;
            }
        }
        let mut frame = Frame::new(w, h);
        copy_rows(&bytes, stride, w, h, &mut frame).unwrap();
        assert_eq!(frame.row(2), &[20, 21, 22, 23, 24, 25, 26, 27]);
        assert!(!frame.data().contains(&0xEE));
        // The last row needs no padding after it; one byte less is refused.
        assert!(copy_rows(&bytes[..stride * (h - 1) + 2 * w], stride, w, h, &mut frame).is_ok());
        let e = copy_rows(&bytes[..stride * (h - 1) + 2 * w - 1], stride, w, h, &mut frame).unwrap_err();
        assert!(e.contains("stride 12"), "{e}");
        assert!(copy_rows(&bytes, 6, w, h, &mut frame).is_err(), "a stride shorter than a row");
    }
}
