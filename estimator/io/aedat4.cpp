#include "estimator/io/aedat4.h"

#include <expat.h>
#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string_view>

#include "estimator/io/aedat4_internal.h"
#include "estimator/io/aedat4_ioheader_generated.h"
#include "estimator/io/byte_reader.h"
#include "estimator/io/input_error.h"

namespace esvio::io {

namespace aedat4_internal {

std::string printable(std::string_view s) {
  std::string out(s.substr(0, 40));
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e) c = '?';
  return out;
}

// The stream a reader reads: the given id, which must have the type, or the first of the type.
const Aedat4Stream& pickStream(const Aedat4File& f, int id, const std::string& type) {
  const Aedat4Stream* s = id >= 0 ? f.stream(id) : f.firstOfType(type);
  const auto fail = [&](const std::string& what) { throw InputError(f.path(), "byte 14", what); };
  if (s == nullptr) {
    fail(id >= 0 ? "no stream " + std::to_string(id) + " in the header"
                 : "no " + type + " stream in the header");
  }
  if (s->type != type)
    fail("stream " + std::to_string(s->id) + " is " + printable(s->type) + ", not " + type);
  return *s;
}

}  // namespace aedat4_internal

using aedat4_internal::printable;

namespace {

constexpr char kMagic[] = "#!AER-DAT4.0\r\n";
constexpr std::size_t kMagicBytes = 14;
constexpr uint32_t kMaxHeaderBytes = 16u << 20;

template <class T>
bool parseInteger(std::string_view s, T* out) {
  if (s.empty()) return false;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), *out);
  return ec == std::errc() && end == s.data() + s.size();
}

// ---- the XML stream description (infoNode) -------------------------------------------------

// The part of DV's XML the readers need:
//   <dv> <node name="outInfo"> <node name="ID"> <attr key="typeIdentifier">EVTS</attr>
//        ... <node name="info"> <attr key="sizeX">320</attr> ...
// Anything else (other nodes, attributes, the per-stream "compression" text) is ignored.
struct XmlParse {
  XML_Parser parser = nullptr;
  std::vector<std::pair<std::string, std::string>> stack;  // element tag, its name attribute
  std::vector<Aedat4Stream> streams;
  Aedat4Stream current;
  bool in_attr = false;
  std::string attr_key;
  std::string text;
  std::string error;

  void stop(const std::string& why) {
    if (error.empty()) error = why;
    XML_StopParser(parser, XML_FALSE);
  }
  // Where we are: 0 elsewhere, 1 directly in a stream node, 2 in its info node.
  int level() const {
    if (stack.size() < 3 || stack[0].first != "dv" || stack[1].first != "node" ||
        stack[1].second != "outInfo" || stack[2].first != "node")
      return 0;
    if (stack.size() == 3) return 1;
    if (stack.size() == 4 && stack[3].first == "node" && stack[3].second == "info") return 2;
    return -1;
  }
  void setAttr() {
    const int where = level();
    const std::string id = std::to_string(current.id);
    if (where == 1) {
      if (attr_key == "typeIdentifier") current.type = text;
      if (attr_key == "originalOutputName") current.name = text;
    } else if (where == 2) {
      if (attr_key == "sizeX" || attr_key == "sizeY") {
        int v = 0;
        if (!parseInteger(std::string_view(text), &v) || v < 1 || v > 32767) {
          stop("stream " + id + ": " + attr_key + " '" + printable(text) +
               "' is not an integer in [1, 32767]");
          return;
        }
        (attr_key == "sizeX" ? current.width : current.height) = v;
      }
      if (attr_key == "source") current.source = text;
      if (attr_key == "tsOffset" && !parseInteger(std::string_view(text), &current.ts_offset_us))
        stop("stream " + id + ": tsOffset '" + printable(text) + "' is not an integer");
    }
  }

  static void start(void* self, const XML_Char* tag, const XML_Char** attrs) {
    auto* p = static_cast<XmlParse*>(self);
    std::string name;
    std::string key;
    for (int i = 0; attrs[i] != nullptr; i += 2) {
      if (std::strcmp(attrs[i], "name") == 0) name = attrs[i + 1];
      if (std::strcmp(attrs[i], "key") == 0) key = attrs[i + 1];
    }
    p->stack.emplace_back(tag, name);
    if (p->stack.size() == 1 && p->stack[0].first != "dv") {
      p->stop("the root element is <" + printable(tag) + ">, expected <dv>");
      return;
    }
    if (p->stack.size() == 3 && p->level() == 1) {  // a stream: <node name="ID">
      p->current = Aedat4Stream();
      if (!parseInteger(std::string_view(name), &p->current.id) || p->current.id < 0) {
        p->stop("outInfo node '" + printable(name) + "' is not a stream id (an integer >= 0)");
        return;
      }
    }
    if (std::strcmp(tag, "attr") == 0) {
      p->in_attr = true;
      p->attr_key = key;
      p->text.clear();
    }
  }
  static void end(void* self, const XML_Char* tag) {
    auto* p = static_cast<XmlParse*>(self);
    if (std::strcmp(tag, "attr") == 0) {
      p->in_attr = false;
      p->stack.pop_back();
      p->setAttr();
      return;
    }
    if (p->stack.size() == 3 && p->level() == 1) {
      for (const Aedat4Stream& s : p->streams) {
        if (s.id == p->current.id) {
          p->stop("stream id " + std::to_string(s.id) + " appears twice in outInfo");
          return;
        }
      }
      if (p->current.type.empty()) {
        p->stop("stream " + std::to_string(p->current.id) + " has no typeIdentifier");
        return;
      }
      p->streams.push_back(p->current);
    }
    p->stack.pop_back();
  }
  static void chars(void* self, const XML_Char* s, int len) {
    auto* p = static_cast<XmlParse*>(self);
    if (!p->in_attr) return;
    if (p->text.size() + static_cast<std::size_t>(len) > (1u << 20)) {
      p->stop("an attribute value longer than 1 MiB");
      return;
    }
    p->text.append(s, static_cast<std::size_t>(len));
  }
  static void doctype(void* self, const XML_Char*, const XML_Char*, const XML_Char*, int) {
    static_cast<XmlParse*>(self)->stop("a DOCTYPE declaration (not allowed)");
  }
};

// Returns "" or the error.
std::string parseInfoXml(const std::string& xml, std::vector<Aedat4Stream>* streams) {
  XmlParse p;
  p.parser = XML_ParserCreate(nullptr);
  if (p.parser == nullptr) throw std::bad_alloc();
  XML_SetUserData(p.parser, &p);
  XML_SetElementHandler(p.parser, &XmlParse::start, &XmlParse::end);
  XML_SetCharacterDataHandler(p.parser, &XmlParse::chars);
  XML_SetStartDoctypeDeclHandler(p.parser, &XmlParse::doctype);
  const bool ok =
      xml.size() <= static_cast<std::size_t>(std::numeric_limits<int>::max()) &&
      XML_Parse(p.parser, xml.data(), static_cast<int>(xml.size()), XML_TRUE) == XML_STATUS_OK;
  std::string err = p.error;
  if (!ok && err.empty()) {
    err = std::string(XML_ErrorString(XML_GetErrorCode(p.parser))) + " at line " +
          std::to_string(XML_GetCurrentLineNumber(p.parser));
  } else if (!err.empty()) {
    err += " (line " + std::to_string(XML_GetCurrentLineNumber(p.parser)) + ")";
  }
  XML_ParserFree(p.parser);
  if (err.empty()) *streams = std::move(p.streams);
  return err;
}

}  // namespace

const char* toString(Aedat4Compression c) {
  switch (c) {
    case Aedat4Compression::kNone:
      return "none";
    case Aedat4Compression::kLz4:
      return "LZ4";
    case Aedat4Compression::kLz4High:
      return "LZ4_HIGH";
    case Aedat4Compression::kZstd:
      return "ZSTD";
    case Aedat4Compression::kZstdHigh:
      return "ZSTD_HIGH";
  }
  return "?";
}

std::string Aedat4Options::validate() const {
  if (stream_id < -1) return "stream_id: -1 (the first of its type) or a stream id >= 0";
  if (max_packet_bytes < 64 || max_packet_bytes > (std::size_t{1} << 32))
    return "max_packet_bytes: must be in [64, 2^32]";
  return "";
}

// ---- the container ---------------------------------------------------------------------------

struct Aedat4File::Impl {
  ByteReader in;
  Aedat4Options options;
  Aedat4Compression compression = Aedat4Compression::kNone;
  int64_t table_pos = -1;
  std::string xml;
  std::vector<Aedat4Stream> streams;
  uint64_t header_end = 0;
  std::size_t index = 0;
  ByteBuffer body;
  LZ4F_dctx* lz4 = nullptr;
  ZSTD_DCtx* zstd = nullptr;

  Impl(ByteReader reader, const Aedat4Options& o) : in(std::move(reader)), options(o) {
    if (std::string e = o.validate(); !e.empty()) throw std::invalid_argument("Aedat4Options." + e);
    readHeader();
  }
  ~Impl() {
    if (lz4 != nullptr) LZ4F_freeDecompressionContext(lz4);
    if (zstd != nullptr) ZSTD_freeDCtx(zstd);
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  void readHeader() {
    char magic[kMagicBytes];
    const std::size_t got = in.read(magic, kMagicBytes);
    if (got < kMagicBytes || std::memcmp(magic, kMagic, kMagicBytes) != 0) {
      in.fail(0, "not an AEDAT 4.0 file: it starts with '" +
                     printable(std::string_view(magic, got)) + "', not '#!AER-DAT4.0\\r\\n'");
    }
    uint8_t size_bytes[4];
    in.readExact(size_bytes, 4, "the IOHeader size");
    const uint32_t size = static_cast<uint32_t>(size_bytes[0]) | size_bytes[1] << 8 |
                          size_bytes[2] << 16 | static_cast<uint32_t>(size_bytes[3]) << 24;
    if (size < 8 || size > kMaxHeaderBytes)
      in.fail(kMagicBytes, "IOHeader size " + std::to_string(size) + " outside [8, 16 MiB]");
    std::vector<uint8_t> buf(4 + size);
    std::memcpy(buf.data(), size_bytes, 4);
    in.readExact(buf.data() + 4, size, "the IOHeader");
    header_end = in.offset();
    flatbuffers::Verifier v(buf.data(), buf.size(), 16, 64);
    if (!aedat4::VerifySizePrefixedIOHeaderBuffer(v))
      in.fail(kMagicBytes, "the IOHeader flatbuffer fails verification (or is not IOHE)");
    const aedat4::IOHeader* h = aedat4::GetSizePrefixedIOHeader(buf.data());
    const auto c = static_cast<int32_t>(h->compression());
    if (c < 0 || c > 4)
      in.fail(kMagicBytes, "IOHeader compression " + std::to_string(c) + " is unknown");
    compression = static_cast<Aedat4Compression>(c);
    table_pos = h->data_table_position();
    if (table_pos != -1 && (table_pos < 0 || static_cast<uint64_t>(table_pos) < header_end)) {
      in.fail(kMagicBytes, "IOHeader dataTablePosition " + std::to_string(table_pos) +
                               " is inside the header (it ends at byte " +
                               std::to_string(header_end) + ")");
    }
    if (h->info_node() == nullptr) in.fail(kMagicBytes, "IOHeader has no infoNode");
    xml = h->info_node()->str();
    if (const std::string e = parseInfoXml(xml, &streams); !e.empty())
      in.fail(kMagicBytes, "IOHeader infoNode XML: " + e);
    if (streams.empty()) in.fail(kMagicBytes, "IOHeader infoNode names no stream (outInfo)");
    if (compression == Aedat4Compression::kLz4 || compression == Aedat4Compression::kLz4High) {
      if (LZ4F_isError(LZ4F_createDecompressionContext(&lz4, LZ4F_VERSION))) throw std::bad_alloc();
    } else if (compression != Aedat4Compression::kNone) {
      zstd = ZSTD_createDCtx();
      if (zstd == nullptr) throw std::bad_alloc();
    }
  }

  const Aedat4Stream* stream(int id) const {
    for (const Aedat4Stream& s : streams)
      if (s.id == id) return &s;
    return nullptr;
  }

  [[noreturn]] void failPacket(uint64_t at, std::size_t k, int sid, const std::string& what) const {
    in.fail(at, "packet " + std::to_string(k) + " (stream " + std::to_string(sid) + "): " + what);
  }

  // Grows body for decompression, up to the packet limit.
  void growBody(uint64_t at, std::size_t k, int sid) {
    const std::size_t cap = options.max_packet_bytes;
    if (body.size() >= cap)
      failPacket(at, k, sid, "decompresses to more than " + std::to_string(cap) + " bytes");
    body.resize(std::min(cap, std::max<std::size_t>(body.size() * 2, 1 << 16)));
  }

  // The packet body [src, src + n) -> body; returns the body's size. src points into the
  // reader's buffer (no copy); body is the aligned buffer the flatbuffer is read from.
  std::size_t decompress(const uint8_t* src, std::size_t n, uint64_t at, std::size_t k, int sid) {
    struct Raw {
      const uint8_t* p;
      std::size_t n;
      const uint8_t* data() const { return p; }
      std::size_t size() const { return n; }
    } raw{src, n};
    if (compression == Aedat4Compression::kNone) {
      body.resize(n);
      if (n > 0) std::memcpy(body.data(), src, n);  // an empty body has no buffer yet (null)
      return n;
    }
    // Room for 4x the packet (typical LZ4 ratios are 2-3x), or what the buffer already has.
    const std::size_t guess =
        std::max({std::size_t{4} * raw.size(), std::size_t{1} << 16, body.capacity()});
    body.resize(0);
    body.resize(std::min(options.max_packet_bytes, guess));
    std::size_t dpos = 0;
    std::size_t spos = 0;
    if (lz4 != nullptr) {
      // stableDst: the frame is decoded into one buffer from its start, so the 64 KiB history
      // of linked blocks (DV's frames link them) is already in place before dst and LZ4 need not
      // copy it aside after every block. When the buffer must grow, its data moves: the frame is
      // then decoded again from the start into the bigger buffer.
      LZ4F_decompressOptions_t opts{};
      opts.stableDst = 1;
      LZ4F_resetDecompressionContext(lz4);
      while (true) {
        if (dpos == body.size()) {
          growBody(at, k, sid);
          LZ4F_resetDecompressionContext(lz4);
          dpos = spos = 0;
        }
        std::size_t dsize = body.size() - dpos;
        std::size_t ssize = raw.size() - spos;
        const std::size_t hint =
            LZ4F_decompress(lz4, body.data() + dpos, &dsize, raw.data() + spos, &ssize, &opts);
        if (LZ4F_isError(hint))
          failPacket(at, k, sid, std::string("LZ4: ") + LZ4F_getErrorName(hint));
        spos += ssize;
        dpos += dsize;
        if (hint == 0) break;  // the frame is complete
        if (spos == raw.size() && dpos < body.size())
          failPacket(at, k, sid, "LZ4: the frame is truncated");
      }
      if (spos != raw.size())
        failPacket(at, k, sid,
                   std::to_string(raw.size() - spos) + " bytes after the end of the LZ4 frame");
    } else {
      ZSTD_DCtx_reset(zstd, ZSTD_reset_session_only);
      ZSTD_inBuffer src{raw.data(), raw.size(), 0};
      while (true) {
        if (dpos == body.size()) growBody(at, k, sid);
        ZSTD_outBuffer dst{body.data(), body.size(), dpos};
        const std::size_t ret = ZSTD_decompressStream(zstd, &dst, &src);
        if (ZSTD_isError(ret))
          failPacket(at, k, sid, std::string("Zstd: ") + ZSTD_getErrorName(ret));
        dpos = dst.pos;
        if (ret == 0) break;  // the frame is complete
        if (src.pos == src.size && dst.pos < dst.size)
          failPacket(at, k, sid, "Zstd: the frame is truncated");
      }
      if (src.pos != src.size)
        failPacket(at, k, sid,
                   std::to_string(src.size - src.pos) + " bytes after the end of the Zstd frame");
    }
    body.resize(dpos);
    return dpos;
  }

  bool nextPacket(int sid, Packet* p) {
    const uint64_t end = table_pos >= 0 ? static_cast<uint64_t>(table_pos) : in.size();
    while (true) {
      const uint64_t at = in.offset();
      if (at == end) return false;
      if (at == in.size()) {  // the file ends before its data table
        in.fail(at, "truncated: the file ends at byte " + std::to_string(at) +
                        ", before its data table at byte " + std::to_string(table_pos));
      }
      uint8_t h[8];
      const std::size_t got = in.read(h, 8);
      if (got < 8 || at + 8 > end) {
        in.fail(at, "truncated: packet " + std::to_string(index) + " header needs 8 bytes, " +
                        std::to_string(std::min<uint64_t>(got, end - at)) + " remain");
      }
      int32_t id = 0;
      int32_t size = 0;
      std::memcpy(&id, h, 4);  // little-endian, as the format and this machine
      std::memcpy(&size, h + 4, 4);
      const std::size_t k = index++;
      if (stream(id) == nullptr)
        failPacket(at, k, id, "stream id " + std::to_string(id) + " is not in the header");
      if (size < 0) failPacket(at, k, id, "negative size " + std::to_string(size));
      if (static_cast<std::size_t>(size) > options.max_packet_bytes) {
        failPacket(at, k, id,
                   "size " + std::to_string(size) + " above the limit " +
                       std::to_string(options.max_packet_bytes));
      }
      const uint64_t body_end = at + 8 + static_cast<uint64_t>(size);
      if (table_pos >= 0 && body_end > static_cast<uint64_t>(table_pos)) {
        failPacket(at, k, id,
                   "its " + std::to_string(size) + " bytes run past the data table at byte " +
                       std::to_string(table_pos));
      }
      if (body_end > in.size()) {
        failPacket(at, k, id,
                   "truncated: its body needs " + std::to_string(size) + " bytes, " +
                       std::to_string(in.size() - at - 8) + " remain");
      }
      if (id != sid) {
        in.skip(static_cast<uint64_t>(size), "a packet body");
        continue;
      }
      const uint8_t* src = in.view(static_cast<std::size_t>(size), "a packet body");
      p->stream_id = id;
      p->index = k;
      p->offset = at;
      p->size = decompress(src, static_cast<std::size_t>(size), at, k, id);
      p->data = body.data();
      return true;
    }
  }
};

Aedat4File::Aedat4File(const std::string& path, const Aedat4Options& options)
    : impl_(std::make_unique<Impl>(ByteReader(path), options)) {}
Aedat4File::Aedat4File(const std::string& name, const void* image, std::size_t size,
                       const Aedat4Options& options)
    : impl_(std::make_unique<Impl>(ByteReader(name, image, size), options)) {}
Aedat4File::~Aedat4File() = default;
Aedat4File::Aedat4File(Aedat4File&&) noexcept = default;
Aedat4File& Aedat4File::operator=(Aedat4File&&) noexcept = default;

const std::string& Aedat4File::path() const { return impl_->in.name(); }
Aedat4Compression Aedat4File::compression() const { return impl_->compression; }
int64_t Aedat4File::dataTablePosition() const { return impl_->table_pos; }
const std::string& Aedat4File::infoXml() const { return impl_->xml; }
const std::vector<Aedat4Stream>& Aedat4File::streams() const { return impl_->streams; }
const Aedat4Stream* Aedat4File::stream(int id) const { return impl_->stream(id); }
const Aedat4Stream* Aedat4File::firstOfType(const std::string& type) const {
  const Aedat4Stream* best = nullptr;
  for (const Aedat4Stream& s : impl_->streams)
    if (s.type == type && (best == nullptr || s.id < best->id)) best = &s;
  return best;
}
bool Aedat4File::nextPacket(int stream_id, Packet* packet) {
  return impl_->nextPacket(stream_id, packet);
}
std::size_t Aedat4File::packetsSeen() const { return impl_->index; }
void Aedat4File::failPacket(const Packet& p, const std::string& what) const {
  impl_->failPacket(p.offset, p.index, p.stream_id, what);
}

}  // namespace esvio::io
