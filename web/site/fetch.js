// Fetching the site's own assets as bytes, with progress (the manifest gives each file's size, since a
// compressed response's Content-Length is not the size of what the reader yields).
export async function fetchBytes(url, expectedBytes, onProgress) {
  const response = await fetch(url);
  if (!response.ok) throw new Error(`${url}: the server answered ${response.status} ${response.statusText}`);
  const total = expectedBytes || Number(response.headers.get('content-length')) || 0;
  if (!response.body) {
    const bytes = new Uint8Array(await response.arrayBuffer());
    onProgress?.(bytes.length, total || bytes.length);
    return bytes;
  }
  const reader = response.body.getReader();
  const chunks = [];
  let received = 0;
  for (;;) {
    const { done, value } = await reader.read();
    if (done) break;
    chunks.push(value);
    received += value.length;
    onProgress?.(received, total);
  }
  const bytes = new Uint8Array(received);
  let at = 0;
  for (const chunk of chunks) {
    bytes.set(chunk, at);
    at += chunk.length;
  }
  return bytes;
}

export async function fetchJson(url) {
  const response = await fetch(url);
  if (!response.ok) throw new Error(`${url}: the server answered ${response.status} ${response.statusText}`);
  try {
    return await response.json();
  } catch (error) {
    throw new Error(`${url}: not valid JSON (${error.message})`);
  }
}

export function showProgress(element, done, total, text) {
  element.hidden = false;
  const fraction = total > 0 ? Math.min(1, done / total) : 0;
  element.querySelector('.bar').style.width = `${(fraction * 100).toFixed(1)}%`;
  element.querySelector('.label').textContent = text;
}
