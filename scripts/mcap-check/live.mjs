// A live view's client, with Foxglove's own protocol library (@foxglove/ws-protocol, over the `ws`
// package): connects to `ws://ADDR`, subscribes to every channel advertised, decodes each protobuf
// message through the FileDescriptorSet the server advertised (@mcap/support's protobufjs), and
// when the server closes at the end of the run compares every state with the CSV of the same run to
// the last bit: `live.mjs ADDR RUN.csv`.
import wsProtocol from "@foxglove/ws-protocol";
import { protobufFromBinaryDescriptor } from "@mcap/support";
import { existsSync } from "node:fs";
import { readFile } from "node:fs/promises";
import WebSocket from "ws";
import { compareState, parseCsv } from "./state.mjs";

const { FoxgloveClient } = wsProtocol;
const [addr, csvPath] = process.argv.slice(2);
const types = new Map(), topics = new Map(), states = [];
const counts = {};
let statuses = [];
let serverName = null;
/** The protocol client's handlers, attached before the socket opens so none of the server's first
 * messages is missed. */
function attach(client) {
  client.on("serverInfo", (info) => { serverName = info.name; });
  client.on("status", (s) => statuses.push(s));
  client.on("advertise", (channels) => {
    for (const c of channels) {
      if (c.encoding !== "protobuf") throw new Error(`channel ${c.topic}: ${c.encoding}`);
      const root = protobufFromBinaryDescriptor(Buffer.from(c.schema, "base64"));
      const id = client.subscribe(c.id);
      types.set(id, root.lookupType(c.schemaName));
      topics.set(id, c.topic);
    }
  });
  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const type = types.get(subscriptionId);
    const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    const decoded = type.toObject(type.decode(bytes), { longs: String, defaults: true });
    const topic = topics.get(subscriptionId);
    counts[topic] = (counts[topic] ?? 0) + 1;
    if (topic === "/nbar/state") states.push([timestamp, decoded]);
    else if (!decoded.entities[0].spheres.length) throw new Error("a scene without joints");
  });
}

// The server may not be listening yet: try for a while.
async function connect() {
  for (let tries = 0; ; tries++) {
    const ws = new WebSocket(`ws://${addr}`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
    const client = new FoxgloveClient({ ws });
    attach(client);
    const closed = new Promise((ok) => ws.on("close", ok));
    try {
      await new Promise((ok, fail) => { ws.once("open", ok); ws.once("error", fail); });
      return closed;
    } catch (e) {
      if (tries > 300) throw e;
      await new Promise((ok) => setTimeout(ok, 50));
    }
  }
}
// Resolves when the server closes the connection (at the end of the run).
await connect();
if (!serverName?.startsWith("nbar")) throw new Error(`server ${serverName}`);
// The run's CSV is committed once every output has finished, the live view among them: wait for it.
for (let tries = 0; !existsSync(csvPath); tries++) {
  if (tries > 200) throw new Error(`${csvPath} was not written`);
  await new Promise((ok) => setTimeout(ok, 50));
}
const csv = parseCsv(await readFile(csvPath, "utf8"));
const column = new Map(csv[0].map((name, k) => [name, k]));
if (states.length !== csv.length - 1) {
  throw new Error(`${states.length} states received, ${csv.length - 1} CSV rows; statuses ${JSON.stringify(statuses)}`);
}
let compared = 0;
states.forEach(([, s], k) => { compared += compareState(s, csv[1 + k], column, `live state ${k}`); });
if (counts["/nbar/scene"] !== states.length) throw new Error(`scenes ${JSON.stringify(counts)}`);
const ended = statuses.find((s) => s.message.includes("the run has ended"));
if (!ended) throw new Error(`no end of run status: ${JSON.stringify(statuses)}`);
console.log(`live view ${addr}: @foxglove/ws-protocol OK: ${JSON.stringify(counts)}, ${states.length} states equal to ${csvPath} to the last bit (${compared} values); "${ended.message}"`);
