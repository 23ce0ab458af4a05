//! The bus on a Linux SocketCAN interface (`can0`: the Piper's USB-CAN adapter; `vcan0`: a
//! virtual bus), one raw socket shared by both halves.

use std::sync::Arc;
use std::time::Duration;

use socketcan::{CanFrame, CanSocket, EmbeddedFrame, Frame as _, Socket, StandardId};

use super::bus::{BusError, CanRx, CanTx};
use super::frames::Frame;

/// The sending half on a SocketCAN interface.
pub struct SocketTx {
    name: String,
    socket: Arc<CanSocket>,
}

/// The receiving half on a SocketCAN interface.
pub struct SocketRx {
    name: String,
    socket: Arc<CanSocket>,
}

fn error(name: &str, reason: impl std::fmt::Display) -> BusError {
    BusError {
        bus: name.to_owned(),
        reason: reason.to_string(),
    }
}

/// Opens the interface `name`.
///
/// # Errors
/// [`BusError`] when there is no such interface or it cannot be opened (down, no permission).
pub fn open_socketcan(name: &str) -> Result<(SocketTx, SocketRx), BusError> {
    let socket = CanSocket::open(name).map_err(|e| {
        error(
            name,
            format!("cannot open the interface ({e}); bring it up with `ip link set {name} up type can bitrate 1000000`"),
        )
    })?;
    let socket = Arc::new(socket);
    Ok((
        SocketTx {
            name: name.to_owned(),
            socket: Arc::clone(&socket),
        },
        SocketRx {
            name: name.to_owned(),
            socket,
        },
    ))
}

impl CanTx for SocketTx {
    fn send(&mut self, frame: &Frame) -> Result<(), BusError> {
        let id = StandardId::new(frame.id).ok_or_else(|| error(&self.name, "not an 11-bit id"))?;
        let can = CanFrame::new(id, &frame.data).ok_or_else(|| error(&self.name, "bad frame"))?;
        self.socket
            .write_frame(&can)
            .map_err(|e| error(&self.name, format!("write failed: {e}")))
    }
}

impl CanRx for SocketRx {
    fn recv(&mut self, timeout: Duration) -> Result<Option<Frame>, BusError> {
        match self.socket.read_frame_timeout(timeout) {
            Ok(CanFrame::Data(f)) if !f.is_extended() => {
                let mut data = [0u8; 8];
                let bytes = f.data();
                data[..bytes.len().min(8)].copy_from_slice(&bytes[..bytes.len().min(8)]);
                Ok(Some(Frame {
                    id: (f.raw_id() & 0x7FF) as u16,
                    data,
                }))
            }
            Ok(_) => Ok(None),
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => Ok(None),
            Err(e) => Err(error(&self.name, format!("read failed: {e}"))),
        }
    }
}
