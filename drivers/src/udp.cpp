#include <dualarm/drivers/udp.hpp>

#include <arpa/inet.h>
#include <cerrno>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <ctime>
#include <stdexcept>
#include <system_error>

namespace dualarm::drivers {

namespace {

sockaddr_in to_sockaddr(const UdpEndpoint& e) noexcept {
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(e.port);
  sa.sin_addr.s_addr = htonl(e.address);
  return sa;
}

UdpEndpoint from_sockaddr(const sockaddr_in& sa) noexcept {
  return UdpEndpoint{ntohl(sa.sin_addr.s_addr), ntohs(sa.sin_port)};
}

// sockaddr_in* -> sockaddr* is the BSD socket API's own idiom.
sockaddr* as_sockaddr(sockaddr_in* sa) noexcept { return reinterpret_cast<sockaddr*>(sa); }
const sockaddr* as_sockaddr(const sockaddr_in* sa) noexcept { return reinterpret_cast<const sockaddr*>(sa); }

}  // namespace

UdpEndpoint parse_udp_endpoint(const std::string& text, std::uint16_t default_port, const std::string& what) {
  const auto fail = [&](const std::string& why) {
    return std::invalid_argument(std::string(what).append(" '").append(text).append("': ").append(why));
  };
  if (text.empty()) throw fail("empty address");
  std::string host = text;
  std::uint16_t port = default_port;
  const auto colon = text.rfind(':');
  if (colon != std::string::npos) {
    host = text.substr(0, colon);
    const std::string p = text.substr(colon + 1);
    char* end = nullptr;
    const long v = std::strtol(p.c_str(), &end, 10);
    if (p.empty() || *end != '\0' || v < 0 || v > 65535) throw fail("port must be 0..65535");
    port = static_cast<std::uint16_t>(v);
  }
  if (host.empty()) throw fail("empty host");
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* res = nullptr;
  const int rc = getaddrinfo(host.c_str(), nullptr, &hints, &res);
  if (rc != 0 || res == nullptr) throw fail(std::string("cannot resolve host: ").append(gai_strerror(rc)));
  sockaddr_in sa{};
  std::memcpy(&sa, res->ai_addr, sizeof sa);
  freeaddrinfo(res);
  return UdpEndpoint{ntohl(sa.sin_addr.s_addr), port};
}

std::string to_string(const UdpEndpoint& e) {
  std::string s;
  for (int i = 3; i >= 0; --i) {
    s.append(std::to_string((e.address >> (8 * i)) & 0xFFU));
    if (i > 0) s.push_back('.');
  }
  s.push_back(':');
  s.append(std::to_string(e.port));
  return s;
}

UdpSocket::UdpSocket(const UdpEndpoint& local, int rcvbuf_bytes) {
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "UDP socket()");
  if (rcvbuf_bytes > 0) (void)::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf_bytes, sizeof rcvbuf_bytes);
  sockaddr_in sa = to_sockaddr(local);
  if (::bind(fd_, as_sockaddr(&sa), sizeof sa) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    throw std::system_error(err, std::generic_category(), "UDP bind to " + to_string(local));
  }
  socklen_t len = sizeof sa;
  if (::getsockname(fd_, as_sockaddr(&sa), &len) == 0) local_ = from_sockaddr(sa);
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

UdpSocket::UdpSocket(UdpSocket&& other) noexcept
    : fd_(other.fd_), local_(other.local_), last_errno_(other.last_errno_) {
  other.fd_ = -1;
}

UdpSocket& UdpSocket::operator=(UdpSocket&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    local_ = other.local_;
    last_errno_ = other.last_errno_;
    other.fd_ = -1;
  }
  return *this;
}

UdpIo UdpSocket::send_to(std::span<const std::uint8_t> bytes, const UdpEndpoint& to) noexcept {
  const sockaddr_in sa = to_sockaddr(to);
  const ssize_t n = ::sendto(fd_, bytes.data(), bytes.size(), MSG_DONTWAIT | MSG_NOSIGNAL, as_sockaddr(&sa), sizeof sa);
  if (n == static_cast<ssize_t>(bytes.size())) return UdpIo::kOk;
  last_errno_ = n < 0 ? errno : EMSGSIZE;
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) return UdpIo::kWouldBlock;
  return UdpIo::kError;
}

UdpIo UdpSocket::receive(std::span<std::uint8_t> buffer, std::size_t& size, UdpEndpoint& from,
                         std::int64_t& t_ns) noexcept {
  sockaddr_in sa{};
  socklen_t len = sizeof sa;
  // MSG_TRUNC: the return value is the datagram's real length, so oversize datagrams are detected.
  const ssize_t n = ::recvfrom(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT | MSG_TRUNC, as_sockaddr(&sa), &len);
  if (n < 0) {
    last_errno_ = errno;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return UdpIo::kWouldBlock;
    // A previous send's ICMP port-unreachable surfaces here on Linux; it is not a receive failure.
    if (errno == ECONNREFUSED) return UdpIo::kWouldBlock;
    return UdpIo::kError;
  }
  t_ns = monotonic_ns();
  from = from_sockaddr(sa);
  if (static_cast<std::size_t>(n) > buffer.size()) {
    size = buffer.size();
    return UdpIo::kTruncated;
  }
  size = static_cast<std::size_t>(n);
  return UdpIo::kOk;
}

bool UdpSocket::wait_readable(int timeout_ms) noexcept {
  pollfd p{fd_, POLLIN, 0};
  int rc = 0;
  do {
    rc = ::poll(&p, 1, timeout_ms);
  } while (rc < 0 && errno == EINTR);
  return rc > 0 && (p.revents & POLLIN) != 0;
}

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

}  // namespace dualarm::drivers
