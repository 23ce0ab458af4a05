//! The CAN bus seen from the driver: a sending half and a receiving half (a reader thread owns
//! the second), an in-memory bus to the firmware emulator, and the `candump -L` log of every
//! frame either way.

use std::io::Write;
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, channel};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use super::frames::Frame;
use crate::dispatch::now_unix_s;

/// The bus is gone or refused a frame.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("CAN bus `{bus}`: {reason}")]
pub struct BusError {
    /// The bus (`can0`, `emulator`).
    pub bus: String,
    /// What happened.
    pub reason: String,
}

/// Sends frames.
pub trait CanTx: Send {
    /// Sends one frame.
    ///
    /// # Errors
    /// [`BusError`] when the bus is gone or the frame was not sent.
    fn send(&mut self, frame: &Frame) -> Result<(), BusError>;
}

/// Receives frames.
pub trait CanRx: Send {
    /// The next frame, or `None` after `timeout`.
    ///
    /// # Errors
    /// [`BusError`] when the bus is gone.
    fn recv(&mut self, timeout: Duration) -> Result<Option<Frame>, BusError>;
}

impl CanTx for Box<dyn CanTx> {
    fn send(&mut self, frame: &Frame) -> Result<(), BusError> {
        (**self).send(frame)
    }
}

impl CanRx for Box<dyn CanRx> {
    fn recv(&mut self, timeout: Duration) -> Result<Option<Frame>, BusError> {
        (**self).recv(timeout)
    }
}

/// One end of an in-memory bus.
pub struct MemoryEnd {
    name: String,
    tx: Sender<Frame>,
    rx: Receiver<Frame>,
}

/// An in-memory bus: what one end sends, the other receives.
pub fn memory_bus(name: &str) -> (MemoryEnd, MemoryEnd) {
    let (a_tx, b_rx) = channel();
    let (b_tx, a_rx) = channel();
    let end = |tx, rx| MemoryEnd {
        name: name.to_owned(),
        tx,
        rx,
    };
    (end(a_tx, a_rx), end(b_tx, b_rx))
}

impl MemoryEnd {
    /// Splits the end into its halves.
    pub fn split(self) -> (MemoryTx, MemoryRx) {
        (
            MemoryTx {
                name: self.name.clone(),
                tx: self.tx,
            },
            MemoryRx {
                name: self.name,
                rx: self.rx,
            },
        )
    }
}

/// The sending half of an in-memory bus end.
pub struct MemoryTx {
    name: String,
    tx: Sender<Frame>,
}

/// The receiving half of an in-memory bus end.
pub struct MemoryRx {
    name: String,
    rx: Receiver<Frame>,
}

impl CanTx for MemoryTx {
    fn send(&mut self, frame: &Frame) -> Result<(), BusError> {
        self.tx.send(*frame).map_err(|_| BusError {
            bus: self.name.clone(),
            reason: "the emulator is gone".to_owned(),
        })
    }
}

impl CanRx for MemoryRx {
    fn recv(&mut self, timeout: Duration) -> Result<Option<Frame>, BusError> {
        match self.rx.recv_timeout(timeout) {
            Ok(f) => Ok(Some(f)),
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) => Err(BusError {
                bus: self.name.clone(),
                reason: "the emulator is gone".to_owned(),
            }),
        }
    }
}

/// A `candump -L` log: `(seconds.micros) <bus> <id>#<data>` per frame, either way.
#[derive(Clone)]
pub struct CanLog {
    bus: String,
    file: Arc<Mutex<std::io::BufWriter<std::fs::File>>>,
}

impl CanLog {
    /// Creates (truncates) the log file.
    ///
    /// # Errors
    /// The I/O error.
    pub fn create(path: &std::path::Path, bus: &str) -> std::io::Result<Self> {
        let file = std::fs::File::create(path)?;
        Ok(Self {
            bus: bus.to_owned(),
            file: Arc::new(Mutex::new(std::io::BufWriter::new(file))),
        })
    }

    /// Appends one frame (a failed write is dropped: the log never stops the arm).
    pub fn record(&self, frame: &Frame) {
        let data: String = frame.data.iter().map(|b| format!("{b:02X}")).collect();
        let line = format!(
            "({:.6}) {} {:03X}#{data}\n",
            now_unix_s(),
            self.bus,
            frame.id
        );
        if let Ok(mut f) = self.file.lock() {
            let _ = f.write_all(line.as_bytes());
            let _ = f.flush();
        }
    }
}

/// A half of a bus with every frame logged.
pub struct Logged<T> {
    /// The half.
    pub inner: T,
    /// The log.
    pub log: CanLog,
}

impl<T: CanTx> CanTx for Logged<T> {
    fn send(&mut self, frame: &Frame) -> Result<(), BusError> {
        self.inner.send(frame)?;
        self.log.record(frame);
        Ok(())
    }
}

impl<T: CanRx> CanRx for Logged<T> {
    fn recv(&mut self, timeout: Duration) -> Result<Option<Frame>, BusError> {
        let frame = self.inner.recv(timeout)?;
        if let Some(f) = &frame {
            self.log.record(f);
        }
        Ok(frame)
    }
}
