#include <dualarm/drivers/seqpacket_can_bus.hpp>

#include <linux/can.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <stdexcept>
#include <string>
#include <system_error>

namespace dualarm::drivers {

SeqpacketCanBus::~SeqpacketCanBus() {
  if (fd_ >= 0) ::close(fd_);
}

bool SeqpacketCanBus::wait_readable(std::chrono::nanoseconds timeout) noexcept {
  pollfd p{fd_, POLLIN, 0};
  const auto ms = std::chrono::ceil<std::chrono::milliseconds>(timeout).count();
  const int r = ::poll(&p, 1, static_cast<int>(ms < 0 ? 0 : ms));
  return r > 0 && (p.revents & (POLLIN | POLLHUP | POLLERR)) != 0;
}

void SeqpacketCanBus::set_receive_filter(std::span<const std::uint32_t> ids) {
  if (ids.size() > filter_ids_.size())
    throw std::invalid_argument("CAN receive filter: " + std::to_string(ids.size()) + " ids, at most " +
                                std::to_string(filter_ids_.size()));
  for (const std::uint32_t id : ids)
    if (id > CAN_SFF_MASK) throw std::invalid_argument("CAN receive filter: id " + std::to_string(id) + " > 0x7FF");
  for (std::size_t i = 0; i < ids.size(); ++i) filter_ids_[i] = ids[i];
  n_filter_ids_ = ids.size();
}

CanIoStatus SeqpacketCanBus::inject(const ::can_frame& f) noexcept {
  switch (write_frame(f)) {
    case RawIo::kOk: ++counters_.tx_frames; return CanIoStatus::kOk;
    case RawIo::kWouldBlock: ++counters_.tx_would_block; return CanIoStatus::kWouldBlock;
    default: ++counters_.io_errors; return CanIoStatus::kError;
  }
}

CanBus::RawIo SeqpacketCanBus::write_frame(const ::can_frame& f) noexcept {
  const ssize_t n = ::send(fd_, &f, sizeof f, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n == static_cast<ssize_t>(sizeof f)) return RawIo::kOk;
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) return RawIo::kWouldBlock;
  last_errno_ = n < 0 ? errno : EIO;
  return RawIo::kError;
}

CanBus::RawIo SeqpacketCanBus::read_frame(::can_frame& f, std::int64_t& t_ns) noexcept {
  // MSG_TRUNC: the real datagram length, so a wrong-sized datagram is seen (and consumed).
  const ssize_t n = ::recv(fd_, &f, sizeof f, MSG_DONTWAIT | MSG_TRUNC);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK) return RawIo::kWouldBlock;
    last_errno_ = errno;
    return RawIo::kError;
  }
  if (n == 0) {  // SOCK_SEQPACKET: 0 is end of stream (the peer closed)
    last_errno_ = ECONNRESET;
    return RawIo::kError;
  }
  t_ns = can_monotonic_ns();
  if (n != static_cast<ssize_t>(sizeof f)) return RawIo::kTruncated;
  if (n_filter_ids_ > 0 && (f.can_id & CAN_ERR_FLAG) == 0U) {
    bool pass = false;
    for (std::size_t i = 0; i < n_filter_ids_ && !pass; ++i) pass = can_exact_filter_matches(filter_ids_[i], f.can_id);
    if (!pass) return RawIo::kFiltered;
  }
  return RawIo::kOk;
}

SeqpacketCanPair make_seqpacket_can_pair() {
  int fds[2] = {-1, -1};
  if (::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0, fds) != 0)
    throw std::system_error(errno, std::generic_category(), "socketpair(AF_UNIX, SOCK_SEQPACKET) for the CAN test bus");
  return SeqpacketCanPair{std::make_unique<SeqpacketCanBus>(fds[0]), std::make_unique<SeqpacketCanBus>(fds[1])};
}

}  // namespace dualarm::drivers
