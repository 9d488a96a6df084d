//! Buffers of the GPU engine: a pool of buffers by role that grow on demand and are reused
//! across calls, uploads (storage and uniform), the read-back of results through a staging
//! buffer (with the kernel timestamps; blocking, or submitted now and finished later so that
//! the next chunk can be submitted first), and the chunk arithmetic under the adapter's limits.

use super::context::{device_err, GpuContext, TIMESTAMP_BYTES};
use hsm_model::error::EngineError;
use std::mem::size_of;

/// A submitted read-back being mapped ([`GpuContext::submit_read`]).
pub(super) struct PendingRead {
    buffer: wgpu::Buffer,
    end: u64,
    sizes: Vec<u64>,
    offsets: Vec<u64>,
    ts_offset: u64,
    index: wgpu::SubmissionIndex,
    mapped: std::sync::mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
}

/// Pooled buffers by role, grown on demand.
#[derive(Default)]
pub(super) struct Pool {
    buffers: Vec<(&'static str, wgpu::Buffer)>,
}

/// Read-back copies are placed at multiples of this (bytes).
const READBACK_ALIGN: u64 = 256;
/// Buffers are allocated in multiples of this (bytes; a vec4 of f32, at least wgpu's copy
/// alignment), and never smaller.
const BUFFER_GRAIN: u64 = 16;

/// Bytes of `n` elements of `T` (host mirror of a shader element).
pub(super) fn bytes_of_n<T>(n: usize) -> u64 {
    n as u64 * size_of::<T>() as u64
}

impl GpuContext {
    /// How many items of `bytes` each fit in one binding (at least 1).
    pub fn items_per_binding(&self, bytes: u64) -> u64 {
        (self.limits.binding / bytes).max(1)
    }

    /// A pooled buffer of at least `size` bytes for `role`.
    fn buffer(
        &self,
        role: &'static str,
        size: u64,
        usage: wgpu::BufferUsages,
    ) -> Result<wgpu::Buffer, EngineError> {
        let size = size.max(BUFFER_GRAIN).next_multiple_of(BUFFER_GRAIN);
        let max_buffer = self.limits.max_buffer;
        if size > max_buffer {
            return Err(EngineError::Device(format!(
                "{role}: {size} bytes exceed the adapter's largest buffer ({max_buffer} bytes)"
            )));
        }
        let mut pool = self
            .pool
            .lock()
            .map_err(|_| EngineError::Device("buffer pool poisoned".into()))?;
        if let Some((_, b)) = pool
            .buffers
            .iter()
            .find(|(r, b)| *r == role && b.size() >= size)
        {
            return Ok(b.clone());
        }
        pool.buffers.retain(|(r, _)| *r != role);
        let alloc = size.next_power_of_two().min(max_buffer).max(size);
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let vscope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let b = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(role),
            size: alloc,
            usage,
            mapped_at_creation: false,
        });
        let ev = pollster::block_on(vscope.pop());
        let eo = pollster::block_on(scope.pop());
        if let Some(e) = eo.or(ev) {
            return Err(device_err(
                &format!("cannot allocate {alloc} bytes for {role}"),
                e,
            ));
        }
        pool.buffers.push((role, b.clone()));
        Ok(b)
    }

    /// A pooled storage buffer of at least `size` bytes (contents undefined).
    pub fn storage(&self, role: &'static str, size: u64) -> Result<wgpu::Buffer, EngineError> {
        self.buffer(
            role,
            size,
            wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_DST
                | wgpu::BufferUsages::COPY_SRC,
        )
    }

    /// A pooled storage buffer holding `data`.
    pub fn upload(&self, role: &'static str, data: &[u8]) -> Result<wgpu::Buffer, EngineError> {
        let b = self.storage(role, data.len() as u64)?;
        self.queue.write_buffer(&b, 0, data);
        Ok(b)
    }

    /// A pooled uniform buffer holding the parameter struct `params`.
    pub fn uniform<T: bytemuck::Pod>(
        &self,
        role: &'static str,
        params: &T,
    ) -> Result<wgpu::Buffer, EngineError> {
        let data = bytemuck::bytes_of(params);
        let b = self.buffer(
            role,
            data.len() as u64,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        )?;
        self.queue.write_buffer(&b, 0, data);
        Ok(b)
    }

    /// Submit `enc` with copies of `reads` (buffer, bytes) into the staging buffer, wait, and
    /// return their bytes. Adds the kernel time to the last-call total.
    pub fn read_back(
        &self,
        enc: wgpu::CommandEncoder,
        reads: &[(&wgpu::Buffer, u64)],
    ) -> Result<Vec<Vec<u8>>, EngineError> {
        let pending = self.submit_read(enc, reads, "staging")?;
        self.finish_read(pending)
    }

    /// Submit `enc` with copies of `reads` (buffer, bytes) into the staging buffer of
    /// `staging` (a role: two reads in flight need two) and start mapping it, without waiting:
    /// the device works on while the host does something else, e.g. submits the next chunk
    /// (double buffering). [`GpuContext::finish_read`] waits and returns the bytes.
    pub fn submit_read(
        &self,
        mut enc: wgpu::CommandEncoder,
        reads: &[(&wgpu::Buffer, u64)],
        staging: &'static str,
    ) -> Result<PendingRead, EngineError> {
        let mut offsets = Vec::with_capacity(reads.len() + 1);
        let mut total = 0u64;
        for (_, size) in reads {
            offsets.push(total);
            total += size.next_multiple_of(READBACK_ALIGN);
        }
        let ts_offset = total;
        if self.timer.is_some() {
            total += READBACK_ALIGN;
        }
        let buffer = self.buffer(
            staging,
            total,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        )?;
        for ((buf, size), off) in reads.iter().zip(&offsets) {
            if *size > 0 {
                enc.copy_buffer_to_buffer(buf, 0, &buffer, *off, *size);
            }
        }
        if let Some(t) = &self.timer {
            enc.resolve_query_set(&t.set, 0..2, &t.resolve, 0);
            enc.copy_buffer_to_buffer(&t.resolve, 0, &buffer, ts_offset, TIMESTAMP_BYTES);
        }
        let index = self.queue.submit([enc.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        let end = total.max(BUFFER_GRAIN);
        buffer
            .slice(0..end)
            .map_async(wgpu::MapMode::Read, move |r| {
                let _ = tx.send(r);
            });
        Ok(PendingRead {
            buffer,
            end,
            sizes: reads.iter().map(|(_, n)| *n).collect(),
            offsets,
            ts_offset,
            index,
            mapped: rx,
        })
    }

    /// Wait for a [`GpuContext::submit_read`] and return its bytes. Adds the kernel time to
    /// the last-call total.
    pub fn finish_read(&self, p: PendingRead) -> Result<Vec<Vec<u8>>, EngineError> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(p.index.clone()),
                timeout: None,
            })
            .map_err(|e| device_err("waiting for the GPU", e))?;
        self.check_health()?;
        match p.mapped.try_recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(device_err("cannot read results back", e)),
            Err(_) => {
                return Err(EngineError::Device(
                    "results were not mapped after the queue finished".into(),
                ))
            }
        }
        let slice = p.buffer.slice(0..p.end);
        let (out, ts) = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| device_err("cannot read results back", e))?;
            let out: Vec<Vec<u8>> = p
                .sizes
                .iter()
                .zip(&p.offsets)
                .map(|(size, off)| view[*off as usize..(*off + *size) as usize].to_vec())
                .collect();
            let ts_offset = p.ts_offset;
            let ts: Option<Vec<u64>> = self.timer.as_ref().map(|_| {
                bytemuck::pod_collect_to_vec(
                    &view[ts_offset as usize..(ts_offset + TIMESTAMP_BYTES) as usize],
                )
            });
            (out, ts)
        };
        p.buffer.unmap();
        if let (Some(t), Some(ts)) = (&self.timer, ts) {
            if ts.len() == 2 && ts[1] >= ts[0] {
                self.add_kernel_ns((ts[1] - ts[0]) as f64 * t.period_ns);
            }
        }
        Ok(out)
    }

    /// Submit `enc` without waiting (its kernel time counted when finished).
    pub fn submit_only(
        &self,
        enc: wgpu::CommandEncoder,
        staging: &'static str,
    ) -> Result<PendingRead, EngineError> {
        self.submit_read(enc, &[], staging)
    }
}
