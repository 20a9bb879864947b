//! PNG encoding off the render thread: frames go over a bounded channel to a writer thread.

use std::path::PathBuf;
use std::sync::mpsc::{SyncSender, sync_channel};
use std::thread::JoinHandle;

/// Error of the PNG writer thread.
#[derive(Debug, thiserror::Error)]
pub enum PngWriteError {
    /// Writing one file failed (the writer stops at the first failure).
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: image::ImageError,
    },
    /// The thread could not be started or it panicked.
    #[error("PNG writer thread: {0}")]
    Thread(String),
}

/// A thread that encodes and writes PNGs in the order they are sent.
pub struct PngWriter {
    tx: Option<SyncSender<(PathBuf, image::RgbaImage)>>,
    join: Option<JoinHandle<Result<usize, PngWriteError>>>,
}

impl PngWriter {
    /// Starts the writer; at most `queue` frames wait in memory (sending blocks beyond).
    ///
    /// # Errors
    /// The OS refuses a thread.
    pub fn new(queue: usize) -> Result<Self, PngWriteError> {
        let (tx, rx) = sync_channel::<(PathBuf, image::RgbaImage)>(queue.max(1));
        let join = std::thread::Builder::new()
            .name("png writer".into())
            .spawn(move || {
                let mut n = 0;
                for (path, img) in rx {
                    img.save(&path)
                        .map_err(|source| PngWriteError::Write { path, source })?;
                    n += 1;
                }
                Ok(n)
            })
            .map_err(|e| PngWriteError::Thread(e.to_string()))?;
        Ok(PngWriter {
            tx: Some(tx),
            join: Some(join),
        })
    }

    /// Queues a frame. Returns false when the writer has stopped (call [`PngWriter::finish`]
    /// for the reason).
    pub fn send(&self, path: PathBuf, img: image::RgbaImage) -> bool {
        self.tx
            .as_ref()
            .is_some_and(|tx| tx.send((path, img)).is_ok())
    }

    /// Waits for every queued frame to be written; returns how many were.
    ///
    /// # Errors
    /// The first write failure.
    pub fn finish(mut self) -> Result<usize, PngWriteError> {
        self.tx.take();
        match self.join.take() {
            Some(j) => j
                .join()
                .map_err(|_| PngWriteError::Thread("panicked".into()))?,
            None => Ok(0),
        }
    }
}

impl Drop for PngWriter {
    fn drop(&mut self) {
        self.tx.take();
        if let Some(j) = self.join.take() {
            let _ = j.join();
        }
    }
}
