// Reads nbar MCAP recordings with the official TypeScript readers, checking every CRC: the indexed
// reader (messages, attachments, metadata through the summary) and the stream reader (every record).
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers } from "@mcap/support";
import { open, readFile } from "node:fs/promises";

// A path may end in `:zstd` or `:none`: the compression every chunk must have.
const decompressHandlers = await loadDecompressHandlers();
const decoder = new TextDecoder();
for (const arg of process.argv.slice(2)) {
  const [path, wanted] = arg.split(/:(?=zstd$|none$)/);
  const handle = await open(path, "r");
  const reader = await McapIndexedReader.Initialize({ readable: new FileHandleReadable(handle), decompressHandlers });
  const topics = {};
  let last = -1n;
  for await (const msg of reader.readMessages({ validateCrcs: true })) {
    const channel = reader.channelsById.get(msg.channelId);
    topics[channel.topic] = (topics[channel.topic] ?? 0) + 1;
    JSON.parse(decoder.decode(msg.data));
    if (msg.logTime < last) throw new Error(`${path}: log times go backwards`);
    last = msg.logTime;
  }
  let attachments = 0;
  for await (const a of reader.readAttachments({ validateCrcs: true })) {
    JSON.parse(decoder.decode(a.data));
    attachments++;
  }
  const metadata = [];
  for await (const m of reader.readMetadata()) metadata.push(m);
  await handle.close();
  if (!topics["/nbar/state"] || topics["/nbar/state"] !== topics["/nbar/scene"]) {
    throw new Error(`${path}: unexpected message counts ${JSON.stringify(topics)}`);
  }
  if (attachments !== 1) throw new Error(`${path}: ${attachments} attachments`);
  if (!metadata.some((m) => m.name === "nbar" && m.metadata.get("version"))) {
    throw new Error(`${path}: no nbar version metadata`);
  }
  const stream = new McapStreamReader({ validateCrcs: true, decompressHandlers, includeChunks: true });
  stream.append(await readFile(path));
  let records = 0;
  let footer = false;
  const compression = new Set();
  for (let r; (r = stream.nextRecord()); ) {
    records++;
    if (r.type === "Footer") footer = true;
    if (r.type === "Chunk") compression.add(r.compression || "none");
  }
  if (!footer || !stream.done()) throw new Error(`${path}: the stream reader did not reach the footer`);
  if (wanted && (compression.size !== 1 || !compression.has(wanted))) {
    throw new Error(`${path}: chunks compressed ${[...compression]}, ${wanted} expected`);
  }
  console.log(`${path}: @mcap/core OK: ${JSON.stringify(topics)}, ${attachments} attachment, ${records} records, chunks ${[...compression]}`);
}
