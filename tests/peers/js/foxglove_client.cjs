// A Foxglove WebSocket client built on @foxglove/ws-protocol's FoxgloveClient (over the `ws`
// package), run by tests/peers/test_foxglove_js.py against `gearbox_sim node --foxglove`.
//
//   node foxglove_client.cjs URL COUNT TIMEOUT_S TOPIC...
//
// Connects (retrying until the server listens), collects serverInfo and the advertised
// channels, subscribes to every TOPIC once it is advertised and prints one JSON object on
// stdout when COUNT messages of each arrived: the negotiated subprotocol, serverInfo, the
// advertised channels and, per topic, the messages (log time as a decimal string, payload in
// base64). Exit 1 on timeout (what it had goes to stderr), 2 on a client error.
//
// The packages come from GEARBOX_PEER_JS (default: target/peer-js of the repository), where
// tests/run_all.sh installs tests/peers/js/package-lock.json with `npm ci`.
"use strict";

const path = require("node:path");
const { createRequire } = require("node:module");

const installDir =
  process.env.GEARBOX_PEER_JS ?? path.join(__dirname, "..", "..", "..", "target", "peer-js");
const load = createRequire(path.join(installDir, "package.json"));
const WebSocket = load("ws");
const { FoxgloveClient } = load("@foxglove/ws-protocol");

// The subprotocol the server negotiates (the foxglove crate 0.30.3: foxglove.sdk.v1 and
// foxglove.sdk.v1.1); v1 advertises schemas inline, as FoxgloveClient expects.
const SUBPROTOCOL = "foxglove.sdk.v1";

const [url, countText, timeoutText, ...topics] = process.argv.slice(2);
const count = Number(countText);
const deadline = Date.now() + Number(timeoutText) * 1000;
if (!url || !(count > 0) || topics.length === 0) {
  console.error("usage: node foxglove_client.cjs URL COUNT TIMEOUT_S TOPIC...");
  process.exit(2);
}

const result = { subprotocol: null, serverInfo: null, channels: [], messages: {} };
for (const topic of topics) {
  result.messages[topic] = [];
}

let finished = false;

function done() {
  return topics.every((t) => result.messages[t].length >= count);
}

function connect() {
  const ws = new WebSocket(url, [SUBPROTOCOL]);
  const client = new FoxgloveClient({ ws });
  const subscriptions = new Map(); // subscription id -> topic
  let opened = false;

  client.on("open", () => {
    opened = true;
    result.subprotocol = ws.protocol;
  });
  client.on("serverInfo", (info) => {
    result.serverInfo = info;
  });
  client.on("advertise", (channels) => {
    for (const channel of channels) {
      result.channels.push(channel);
      if (topics.includes(channel.topic)) {
        subscriptions.set(client.subscribe(channel.id), channel.topic);
      }
    }
  });
  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const topic = subscriptions.get(subscriptionId);
    if (topic === undefined) {
      console.error(`message for unknown subscription ${subscriptionId}`);
      process.exit(2);
    }
    const list = result.messages[topic];
    if (list.length < count) {
      const bytes = Buffer.from(data.buffer, data.byteOffset, data.byteLength);
      list.push({ logTime: timestamp.toString(), payload: bytes.toString("base64") });
    }
    if (done() && !finished) {
      finished = true;
      process.stdout.write(JSON.stringify(result) + "\n", () => {
        client.close();
        process.exit(0);
      });
    }
  });
  client.on("error", (error) => {
    if (!opened && Date.now() < deadline) {
      return; // not listening yet: "close" follows and retries
    }
    console.error(`client error: ${error && error.message}`);
    process.exit(2);
  });
  client.on("close", (event) => {
    if (!opened && Date.now() < deadline) {
      setTimeout(connect, 100);
      return;
    }
    if (!done()) {
      console.error(`closed before every message arrived (code ${event && event.code})`);
      console.error(JSON.stringify(result));
      process.exit(1);
    }
  });
}

setTimeout(() => {
  console.error("timed out");
  console.error(JSON.stringify(result));
  process.exit(1);
}, Math.max(0, deadline - Date.now()));
connect();
