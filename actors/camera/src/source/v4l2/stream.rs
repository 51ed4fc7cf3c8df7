//! V4L2 memory-mapped streaming I/O with the buffer timestamps: `VIDIOC_REQBUFS`, `QUERYBUF`
//! and `mmap`, `QBUF` / `DQBUF`, `STREAMON` / `STREAMOFF`, waiting with `poll(2)`.
//!
//! linuxvideo's own stream hands out a dequeued buffer's bytes but not its `timestamp`,
//! `sequence` or timestamp flags, and its dequeue cannot time out; a frame's capture time
//! and the driver's dropped frames need both, and a thread that must stop needs the
//! timeout. The structures are `linux/videodev2.h`'s as laid out on 64-bit Linux; the
//! device is opened and its format negotiated through linuxvideo before this takes its
//! descriptor.

use std::ffi::c_void;
use std::io;
use std::os::fd::{AsRawFd, RawFd};
use std::time::Duration;

use linuxvideo::VideoCaptureDevice;

#[cfg(not(all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64", target_arch = "riscv64"))))]
compile_error!("the `v4l2` feature supports 64-bit Linux on x86_64, aarch64 and riscv64");

/// `V4L2_BUF_TYPE_VIDEO_CAPTURE`.
const BUF_TYPE_VIDEO_CAPTURE: u32 = 1;
/// `V4L2_MEMORY_MMAP`.
const MEMORY_MMAP: u32 = 1;
/// `V4L2_BUF_FLAG_ERROR`: the data may be corrupted.
pub(crate) const FLAG_ERROR: u32 = 0x0000_0040;
/// `V4L2_BUF_FLAG_TIMESTAMP_MASK` and `..._MONOTONIC`: the timestamp's clock.
const FLAG_TIMESTAMP_MASK: u32 = 0x0000_e000;
const FLAG_TIMESTAMP_MONOTONIC: u32 = 0x0000_2000;

/// `struct v4l2_requestbuffers`.
#[repr(C)]
// The kernel's layout: every field is there for it, whether this code reads it or not.
#[allow(dead_code)]
#[derive(Default)]
struct RequestBuffers {
    count: u32,
    type_: u32,
    memory: u32,
    capabilities: u32,
    flags: u8,
    reserved: [u8; 3],
}

/// `struct v4l2_timecode`.
#[repr(C)]
// The kernel's layout: every field is there for it, whether this code reads it or not.
#[allow(dead_code)]
#[derive(Default, Clone, Copy)]
struct Timecode {
    type_: u32,
    flags: u32,
    frames: u8,
    seconds: u8,
    minutes: u8,
    hours: u8,
    userbits: [u8; 4],
}

/// The `m` union of `struct v4l2_buffer`.
#[repr(C)]
// The kernel's layout: every field is there for it, whether this code reads it or not.
#[allow(dead_code)]
#[derive(Clone, Copy)]
union BufferMemory {
    offset: u32,
    userptr: libc::c_ulong,
    planes: *mut c_void,
    fd: i32,
}

/// `struct v4l2_buffer`.
#[repr(C)]
// The kernel's layout: every field is there for it, whether this code reads it or not.
#[allow(dead_code)]
#[derive(Clone, Copy)]
struct Buffer {
    index: u32,
    type_: u32,
    bytesused: u32,
    flags: u32,
    field: u32,
    timestamp: libc::timeval,
    timecode: Timecode,
    sequence: u32,
    memory: u32,
    m: BufferMemory,
    length: u32,
    reserved2: u32,
    request_fd: i32,
}

// The kernel's sizes on 64-bit Linux: the ioctl numbers below encode them.
const _: () = assert!(std::mem::size_of::<RequestBuffers>() == 20);
const _: () = assert!(std::mem::size_of::<Buffer>() == 88);

impl Buffer {
    fn new(index: u32) -> Self {
        Self {
            index,
            type_: BUF_TYPE_VIDEO_CAPTURE,
            bytesused: 0,
            flags: 0,
            field: 0,
            timestamp: libc::timeval { tv_sec: 0, tv_usec: 0 },
            timecode: Timecode::default(),
            sequence: 0,
            memory: MEMORY_MMAP,
            m: BufferMemory { userptr: 0 },
            length: 0,
            reserved2: 0,
            request_fd: 0,
        }
    }
}

/// `_IOC(dir, 'V', nr, size)` as asm-generic encodes it (x86_64, aarch64, riscv64).
const fn ioc(dir: u64, nr: u64, size: usize) -> u64 {
    (dir << 30) | ((size as u64) << 16) | ((b'V' as u64) << 8) | nr
}
const WRITE: u64 = 1;
const READ_WRITE: u64 = 3;
const VIDIOC_REQBUFS: u64 = ioc(READ_WRITE, 8, std::mem::size_of::<RequestBuffers>());
const VIDIOC_QUERYBUF: u64 = ioc(READ_WRITE, 9, std::mem::size_of::<Buffer>());
const VIDIOC_QBUF: u64 = ioc(READ_WRITE, 15, std::mem::size_of::<Buffer>());
const VIDIOC_DQBUF: u64 = ioc(READ_WRITE, 17, std::mem::size_of::<Buffer>());
const VIDIOC_STREAMON: u64 = ioc(WRITE, 18, std::mem::size_of::<libc::c_int>());
const VIDIOC_STREAMOFF: u64 = ioc(WRITE, 19, std::mem::size_of::<libc::c_int>());

/// `ioctl(fd, request, arg)`, again on EINTR.
///
/// # Safety
/// `arg` must point to the structure `request` reads and writes.
unsafe fn ioctl<T>(fd: RawFd, request: u64, arg: *mut T) -> io::Result<()> {
    loop {
        // SAFETY: the caller passes the structure this request expects.
        if unsafe { libc::ioctl(fd, request as _, arg) } != -1 {
            return Ok(());
        }
        let e = io::Error::last_os_error();
        if e.kind() != io::ErrorKind::Interrupted {
            return Err(e);
        }
    }
}

/// One driver buffer mapped into this process.
struct Mapping {
    ptr: *mut c_void,
    len: usize,
}

/// A buffer the driver filled, held until it is given back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Filled {
    index: u32,
    /// Bytes of frame data in it.
    pub(crate) bytes_used: usize,
    /// `V4L2_BUF_FLAG_*`.
    pub(crate) flags: u32,
    /// The driver's frame counter.
    pub(crate) sequence: u32,
    /// When the frame was captured, nanoseconds of CLOCK_MONOTONIC, if the driver stamps in
    /// that clock.
    pub(crate) timestamp_ns: Option<u64>,
}

/// A streaming capture device.
pub(crate) struct Stream {
    device: VideoCaptureDevice,
    buffers: Vec<Mapping>,
    held: Option<Filled>,
}

// SAFETY: the mappings are this value's alone (nothing else holds their pointers), so it may
// move to another thread with them.
unsafe impl Send for Stream {}

impl Stream {
    /// Map `count` buffers of `device` (the driver may give fewer), queue them all and start
    /// streaming.
    pub(crate) fn start(device: VideoCaptureDevice, count: u32) -> io::Result<Self> {
        let fd = device.as_raw_fd();
        let mut req =
            RequestBuffers { count, type_: BUF_TYPE_VIDEO_CAPTURE, memory: MEMORY_MMAP, ..Default::default() };
        // SAFETY: REQBUFS takes a v4l2_requestbuffers.
        unsafe { ioctl(fd, VIDIOC_REQBUFS, &mut req) }?;
        if req.count == 0 {
            return Err(io::Error::other("the driver gave no capture buffers"));
        }
        let mut stream = Self { device, buffers: Vec::with_capacity(req.count as usize), held: None };
        for index in 0..req.count {
            let mut buf = Buffer::new(index);
            // SAFETY: QUERYBUF takes a v4l2_buffer.
            unsafe { ioctl(fd, VIDIOC_QUERYBUF, &mut buf) }?;
            let len = buf.length as usize;
            // SAFETY: for MMAP buffers QUERYBUF sets the `offset` member of the union.
            let offset = unsafe { buf.m.offset };
            // SAFETY: maps the driver's buffer `index` read-only, as QUERYBUF describes it;
            // unmapped on drop.
            let ptr =
                unsafe { libc::mmap(std::ptr::null_mut(), len, libc::PROT_READ, libc::MAP_SHARED, fd, offset.into()) };
            if ptr == libc::MAP_FAILED {
                return Err(io::Error::last_os_error());
            }
            stream.buffers.push(Mapping { ptr, len });
        }
        for index in 0..req.count {
            stream.queue(index)?;
        }
        let mut kind = BUF_TYPE_VIDEO_CAPTURE as libc::c_int;
        // SAFETY: STREAMON takes the buffer type as an int.
        unsafe { ioctl(fd, VIDIOC_STREAMON, &mut kind) }?;
        Ok(stream)
    }

    fn queue(&mut self, index: u32) -> io::Result<()> {
        let mut buf = Buffer::new(index);
        // SAFETY: QBUF takes a v4l2_buffer.
        unsafe { ioctl(self.device.as_raw_fd(), VIDIOC_QBUF, &mut buf) }
    }

    /// Give the held buffer back to the driver.
    pub(crate) fn requeue(&mut self) -> io::Result<()> {
        match self.held.take() {
            Some(f) => self.queue(f.index),
            None => Ok(()),
        }
    }

    /// Wait at most `wait` for the next filled buffer and hold it (giving back the one held
    /// before). `None`: none within `wait`.
    pub(crate) fn dequeue(&mut self, wait: Duration) -> io::Result<Option<Filled>> {
        self.requeue()?;
        let fd = self.device.as_raw_fd();
        let mut pfd = libc::pollfd { fd, events: libc::POLLIN, revents: 0 };
        let ms = libc::c_int::try_from(wait.as_millis()).unwrap_or(libc::c_int::MAX);
        // SAFETY: one valid pollfd.
        match unsafe { libc::poll(&mut pfd, 1, ms) } {
            0 => return Ok(None),
            -1 => {
                let e = io::Error::last_os_error();
                return if e.kind() == io::ErrorKind::Interrupted { Ok(None) } else { Err(e) };
            }
            _ => {}
        }
        if pfd.revents & (libc::POLLERR | libc::POLLHUP | libc::POLLNVAL) != 0 && pfd.revents & libc::POLLIN == 0 {
            return Err(io::Error::other(format!("the device reports poll events {:#x}", pfd.revents)));
        }
        let mut buf = Buffer::new(0);
        // SAFETY: DQBUF takes a v4l2_buffer.
        unsafe { ioctl(fd, VIDIOC_DQBUF, &mut buf) }?;
        let Some(mapping) = self.buffers.get(buf.index as usize) else {
            return Err(io::Error::other(format!(
                "the driver dequeued buffer {} of {}",
                buf.index,
                self.buffers.len()
            )));
        };
        let bytes_used = if buf.bytesused == 0 { mapping.len } else { (buf.bytesused as usize).min(mapping.len) };
        let monotonic = buf.flags & FLAG_TIMESTAMP_MASK == FLAG_TIMESTAMP_MONOTONIC;
        let filled = Filled {
            index: buf.index,
            bytes_used,
            flags: buf.flags,
            sequence: buf.sequence,
            timestamp_ns: monotonic
                .then(|| crate::clock::timespec_ns(buf.timestamp.tv_sec, buf.timestamp.tv_usec.saturating_mul(1000))),
        };
        self.held = Some(filled);
        Ok(Some(filled))
    }

    /// The held buffer's frame data.
    pub(crate) fn data(&self) -> Option<&[u8]> {
        let f = self.held?;
        let m = &self.buffers[f.index as usize];
        // SAFETY: the mapping is `m.len` readable bytes until drop, and the driver does not
        // write a buffer while it is dequeued (held).
        Some(unsafe { std::slice::from_raw_parts(m.ptr.cast::<u8>(), f.bytes_used) })
    }
}

impl Drop for Stream {
    fn drop(&mut self) {
        let fd = self.device.as_raw_fd();
        let mut kind = BUF_TYPE_VIDEO_CAPTURE as libc::c_int;
        // SAFETY: STREAMOFF takes the buffer type as an int; it also dequeues every buffer.
        let _ = unsafe { ioctl(fd, VIDIOC_STREAMOFF, &mut kind) };
        for m in &self.buffers {
            // SAFETY: each was mapped with this length in `start`, and no slice of it outlives
            // `&self`.
            unsafe { libc::munmap(m.ptr, m.len) };
        }
        let mut req =
            RequestBuffers { count: 0, type_: BUF_TYPE_VIDEO_CAPTURE, memory: MEMORY_MMAP, ..Default::default() };
        // SAFETY: REQBUFS with count 0 frees the driver's buffers.
        let _ = unsafe { ioctl(fd, VIDIOC_REQBUFS, &mut req) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ioctl_numbers_are_the_kernels() {
        // From linux/videodev2.h on x86_64 and aarch64.
        assert_eq!(VIDIOC_REQBUFS, 0xC014_5608);
        assert_eq!(VIDIOC_QUERYBUF, 0xC058_5609);
        assert_eq!(VIDIOC_QBUF, 0xC058_560F);
        assert_eq!(VIDIOC_DQBUF, 0xC058_5611);
        assert_eq!(VIDIOC_STREAMON, 0x4004_5612);
        assert_eq!(VIDIOC_STREAMOFF, 0x4004_5613);
        assert_eq!(std::mem::offset_of!(Buffer, timestamp), 24);
        assert_eq!(std::mem::offset_of!(Buffer, sequence), 56);
        assert_eq!(std::mem::offset_of!(Buffer, m), 64);
        assert_eq!(std::mem::offset_of!(Buffer, length), 72);
    }
}
