#pragma once
/// @file A non-blocking UDP/IPv4 socket for the cycle's links (HSC, RDT) and for hostsim's wire
/// servers. Construction binds (start-up: may throw); send and receive never block, never allocate
/// and return status codes. Source filtering is the caller's job (compare `from` with the peer), so
/// foreign packets can be counted rather than silently discarded by connect().

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace dualarm::drivers {

/// An IPv4 address and port, host byte order.
struct UdpEndpoint {
  std::uint32_t address = 0x7F000001U;  ///< 127.0.0.1
  std::uint16_t port = 0;               ///< 0 = any (bind: an ephemeral port)
  friend bool operator==(const UdpEndpoint&, const UdpEndpoint&) = default;
};

/// "a.b.c.d:port", "host:port" or "host" (then `default_port`). Names are resolved with
/// getaddrinfo (IPv4). Start-up only. @throws std::invalid_argument naming `what` and the text.
[[nodiscard]] UdpEndpoint parse_udp_endpoint(const std::string& text, std::uint16_t default_port,
                                             const std::string& what);
/// "a.b.c.d:port". Not real-time safe (allocates).
[[nodiscard]] std::string to_string(const UdpEndpoint& e);

enum class UdpIo : std::uint8_t {
  kOk = 0,
  kWouldBlock,  ///< nothing to read / the send buffer is full
  kTruncated,   ///< the datagram was larger than the buffer (received part is dropped)
  kError,       ///< any other socket error (errno kept in last_errno())
};

/// One bound, non-blocking UDP socket. Move-only; closes on destruction.
class UdpSocket {
 public:
  /// Binds to `local` (port 0: ephemeral, see local()). @param rcvbuf_bytes SO_RCVBUF (0: default).
  /// @throws std::system_error with the endpoint in the message. Start-up only.
  explicit UdpSocket(const UdpEndpoint& local, int rcvbuf_bytes = 0);
  ~UdpSocket();
  UdpSocket(UdpSocket&& other) noexcept;
  UdpSocket& operator=(UdpSocket&& other) noexcept;
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  /// Sends one datagram. @note Real-time safe: one non-blocking sendto(), no allocation, no throw.
  [[nodiscard]] UdpIo send_to(std::span<const std::uint8_t> bytes, const UdpEndpoint& to) noexcept;

  /// Receives one datagram into `buffer`; `size` its length, `from` its source, `t_ns` the receive
  /// time (CLOCK_MONOTONIC, read right after the call). A datagram larger than `buffer` gives
  /// kTruncated (and is consumed). @note Real-time safe: one non-blocking recvfrom(), no allocation.
  [[nodiscard]] UdpIo receive(std::span<std::uint8_t> buffer, std::size_t& size, UdpEndpoint& from,
                              std::int64_t& t_ns) noexcept;

  /// Waits until a datagram is readable or `timeout_ms` passes. Blocking: start-up, tools and
  /// simulator threads only, never on the cycle. @return true if readable.
  [[nodiscard]] bool wait_readable(int timeout_ms) noexcept;

  /// The bound address (with the actual port after binding port 0).
  [[nodiscard]] const UdpEndpoint& local() const noexcept { return local_; }
  [[nodiscard]] int fd() const noexcept { return fd_; }
  [[nodiscard]] int last_errno() const noexcept { return last_errno_; }

 private:
  int fd_ = -1;
  UdpEndpoint local_{};
  int last_errno_ = 0;
};

/// CLOCK_MONOTONIC in ns. @note Real-time safe (vDSO).
[[nodiscard]] std::int64_t monotonic_ns() noexcept;

}  // namespace dualarm::drivers
