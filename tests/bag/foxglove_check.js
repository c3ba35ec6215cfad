// Opens MCAP files with the libraries Foxglove and Lichtblick read them with (@mcap/core's
// indexed and streaming readers, @mcap/support's decompressors, @foxglove/omgidl-parser and
// -serialization for the omgidl schemas and CDR messages) and decodes every message.
// usage: NODE_PATH=<node_modules> node foxglove_check.js FILE...
// Prints one JSON line per file; exits 1 if any file fails.
"use strict";
const fs = require("fs/promises");
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const { FileHandleReadable } = require("@mcap/nodejs");
const { loadDecompressHandlers } = require("@mcap/support");
const { parseIDL } = require("@foxglove/omgidl-parser");
const { MessageReader } = require("@foxglove/omgidl-serialization");

async function check(path, decompressHandlers) {
  const handle = await fs.open(path, "r");
  try {
    const reader = await McapIndexedReader.Initialize({
      readable: new FileHandleReadable(handle),
      decompressHandlers,
    });
    const decoders = new Map();
    for (const [id, channel] of reader.channelsById) {
      const schema = reader.schemasById.get(channel.schemaId);
      if (schema.encoding !== "omgidl" || channel.messageEncoding !== "cdr") {
        throw new Error(`${channel.topic}: ${schema.encoding}/${channel.messageEncoding}`);
      }
      const text = new TextDecoder().decode(schema.data);
      decoders.set(id, new MessageReader(schema.name, parseIDL(text)));
    }
    const counts = {};
    let indexed = 0;
    for await (const message of reader.readMessages()) {
      const channel = reader.channelsById.get(message.channelId);
      decoders.get(message.channelId).readMessage(message.data);
      counts[channel.topic] = (counts[channel.topic] ?? 0) + 1;
      ++indexed;
    }
    const statistics = Number(reader.statistics?.messageCount ?? -1n);
    // The whole file again, record by record, with every CRC checked.
    const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
    stream.append(await fs.readFile(path));
    let streamed = 0;
    let footer = false;
    for (let r; (r = stream.nextRecord()); ) {
      if (r.type === "Message") ++streamed;
      if (r.type === "Footer") footer = true;
    }
    if (!stream.done() || !footer) throw new Error("the stream reader did not reach the end");
    if (indexed !== statistics || streamed !== statistics) {
      throw new Error(`counts differ: statistics ${statistics}, indexed ${indexed}, streamed ${streamed}`);
    }
    return { file: path, ok: true, messages: indexed, chunks: reader.chunkIndexes.length, counts };
  } finally {
    await handle.close();
  }
}

(async () => {
  const decompressHandlers = await loadDecompressHandlers();
  let failed = false;
  for (const path of process.argv.slice(2)) {
    try {
      console.log(JSON.stringify(await check(path, decompressHandlers)));
    } catch (e) {
      failed = true;
      console.log(JSON.stringify({ file: path, ok: false, error: String(e?.stack ?? e) }));
    }
  }
  process.exit(failed ? 1 : 0);
})();
