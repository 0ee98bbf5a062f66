// The page's header: the status badge (`loading`, `ready`, `running`, `error`), the backend badge and
// selector, and the error banner; and `action`, which runs one user action with them: `running` while
// any action runs, its error shown (and passed on), the page kept usable.
import { $ } from './dom.js';

export class Status {
  constructor(api) {
    this.api = api;
    this.running = 0;
  }

  set(status) {
    this.api.status = status;
    $('status').textContent = status;
    $('status').dataset.status = status;
  }

  // A `BackendInfo` reply: the backend in use, and why WebGPU is not, when it was tried or passed over.
  showBackend(info) {
    this.api.backend = info.backend;
    $('backend-select').value = info.backend;
    const why = info.cpuReason ?? (info.webgpuError ? `no WebGPU: ${info.webgpuError}` : null);
    $('backend').textContent = info.backend === 'webgpu' ? 'WebGPU' : `CPU${why ? ` (${why})` : ''}`;
  }

  showError(error) {
    const message = String(error?.message ?? error);
    this.api.lastError = message;
    $('error').textContent = message;
    $('error').hidden = false;
    console.error(message);
  }

  clearError() {
    this.api.lastError = null;
    $('error').hidden = true;
  }

  async action(work) {
    this.running += 1;
    this.set('running');
    try {
      return await work();
    } catch (error) {
      this.showError(error);
      throw error;
    } finally {
      this.running -= 1;
      if (this.running === 0 && this.api.status !== 'error') this.set('ready');
    }
  }
}
