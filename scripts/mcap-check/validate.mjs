// Reads nbar MCAP recordings with the official TypeScript readers, checking every CRC: the indexed
// reader (messages, attachments, metadata through the summary) and the stream reader (every record).
// JSON messages are parsed; protobuf messages are decoded through the FileDescriptorSet of their
// channel's schema (@mcap/support's protobuf support, protobufjs), and where a CSV of the same run
// lies beside a recording (`run.mcap`, `run.csv`) every state message is compared with its row to
// the last bit.
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers, protobufFromBinaryDescriptor } from "@mcap/support";
import { existsSync } from "node:fs";
import { open, readFile } from "node:fs/promises";
import { compareState, parseCsv } from "./state.mjs";


// A path may end in `:zstd` or `:none`: the compression every chunk must have.
const decompressHandlers = await loadDecompressHandlers();
const decoder = new TextDecoder();
for (const arg of process.argv.slice(2)) {
  const [path, wanted] = arg.split(/:(?=zstd$|none$)/);
  const handle = await open(path, "r");
  const reader = await McapIndexedReader.Initialize({ readable: new FileHandleReadable(handle), decompressHandlers });
  const topics = {};
  const types = new Map();
  const csvPath = path.replace(/\.mcap$/, ".csv");
  const csv = existsSync(csvPath) ? parseCsv(await readFile(csvPath, "utf8")) : null;
  const column = csv ? new Map(csv[0].map((name, k) => [name, k])) : null;
  let states = 0, compared = 0;
  let last = -1n;
  for await (const msg of reader.readMessages({ validateCrcs: true })) {
    const channel = reader.channelsById.get(msg.channelId);
    topics[channel.topic] = (topics[channel.topic] ?? 0) + 1;
    if (channel.messageEncoding === "protobuf") {
      const schema = reader.schemasById.get(channel.schemaId);
      if (schema.encoding !== "protobuf") throw new Error(`${path}: schema ${schema.name} is ${schema.encoding}`);
      if (!types.has(schema.id)) types.set(schema.id, protobufFromBinaryDescriptor(schema.data).lookupType(schema.name));
      const decoded = types.get(schema.id).toObject(types.get(schema.id).decode(msg.data), { longs: String, defaults: true });
      if (channel.topic === "/nbar/state") {
        if (csv) compared += compareState(decoded, csv[1 + states], column, `${path} message ${states}`);
        states++;
      } else if (!decoded.entities[0].spheres.length) {
        throw new Error(`${path}: a scene without joints`);
      }
    } else {
      JSON.parse(decoder.decode(msg.data));
    }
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
  if (csv && states !== csv.length - 1) throw new Error(`${path}: ${states} states, ${csv.length - 1} CSV rows`);
  const against = csv ? `, ${states} states equal to ${csvPath} to the last bit (${compared} values)` : "";
  console.log(`${path}: @mcap/core OK: ${JSON.stringify(topics)}, ${attachments} attachment, ${records} records, chunks ${[...compression]}${against}`);
}
