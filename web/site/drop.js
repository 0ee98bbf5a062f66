// Files from a drop (folders walked, with their relative paths) or a file picker, as {path, file}.
function readEntry(entry) {
  if (entry.isFile) {
    return new Promise((resolve, reject) =>
      entry.file((file) => resolve([{ path: entry.fullPath.replace(/^\//, ''), file }]), reject));
  }
  if (!entry.isDirectory) return Promise.resolve([]);
  const reader = entry.createReader();
  return new Promise((resolve, reject) => {
    const all = [];
    const more = () => reader.readEntries(async (entries) => {
      if (entries.length === 0) {
        try {
          resolve((await Promise.all(all.map(readEntry))).flat());
        } catch (error) {
          reject(error);
        }
        return;
      }
      all.push(...entries);
      more();
    }, reject);
    more();
  });
}

export async function filesFromDrop(dataTransfer) {
  const entries = [...(dataTransfer.items || [])]
    .map((item) => (item.kind === 'file' && item.webkitGetAsEntry ? item.webkitGetAsEntry() : null))
    .filter(Boolean);
  if (entries.length > 0) return (await Promise.all(entries.map(readEntry))).flat();
  return [...(dataTransfer.files || [])].map((file) => ({ path: file.name, file }));
}

export function filesFromInput(input) {
  return [...input.files].map((file) => ({ path: file.webkitRelativePath || file.name, file }));
}

// {path, bytes: Uint8Array} for the engine, from File objects, {path, file} or {path, bytes}.
export async function withBytes(files) {
  return Promise.all([...files].map(async (f) => {
    if (f instanceof File) return { path: f.webkitRelativePath || f.name, bytes: new Uint8Array(await f.arrayBuffer()) };
    if (f.bytes) return { path: f.path, bytes: f.bytes instanceof Uint8Array ? f.bytes : new Uint8Array(f.bytes) };
    return { path: f.path, bytes: new Uint8Array(await f.file.arrayBuffer()) };
  }));
}
