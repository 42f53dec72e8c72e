// Reads nbar MCAP recordings with the official TypeScript readers, checking every CRC: the indexed
// reader (messages, attachments, metadata through the summary) and the stream reader (every record).
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { open, readFile } from "node:fs/promises";

const decoder = new TextDecoder();
for (const path of process.argv.slice(2)) {
  const handle = await open(path, "r");
  const reader = await McapIndexedReader.Initialize({ readable: new FileHandleReadable(handle) });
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
  const stream = new McapStreamReader({ validateCrcs: true });
  stream.append(await readFile(path));
  let records = 0;
  let footer = false;
  for (let r; (r = stream.nextRecord()); ) {
    records++;
    if (r.type === "Footer") footer = true;
  }
  if (!footer || !stream.done()) throw new Error(`${path}: the stream reader did not reach the footer`);
  console.log(`${path}: @mcap/core OK: ${JSON.stringify(topics)}, ${attachments} attachment, ${records} records`);
}
