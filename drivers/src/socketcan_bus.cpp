#include <dualarm/drivers/socketcan_bus.hpp>

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace dualarm::drivers {

namespace {

// The CMSG_* macros are C casts; keep them in these few helpers.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wcast-align"
constexpr std::size_t kControlNeeded = CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t));
cmsghdr* first_cmsg(msghdr* m) noexcept { return CMSG_FIRSTHDR(m); }
cmsghdr* next_cmsg(msghdr* m, cmsghdr* c) noexcept { return CMSG_NXTHDR(m, c); }
const unsigned char* cmsg_data(cmsghdr* c) noexcept { return CMSG_DATA(c); }
#pragma GCC diagnostic pop

std::string errno_text(int e) { return std::string(std::strerror(e)) + " (errno " + std::to_string(e) + ")"; }

std::int64_t to_ns(const timespec& t) noexcept {
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

}  // namespace

std::uint32_t socketcan_default_error_mask() noexcept {
  return CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_TRX | CAN_ERR_ACK | CAN_ERR_BUSOFF |
         CAN_ERR_RESTARTED;
}

SocketCanBus::SocketCanBus(const SocketCanOptions& options, std::span<const std::uint32_t> filter_ids)
    : options_(options) {
  static_assert(kControlNeeded <= std::tuple_size_v<decltype(control_)>, "cmsg buffer too small");
  const std::string where = "SocketCAN '" + options_.interface_name + "': ";
  if (options_.interface_name.empty() || options_.interface_name.size() >= IFNAMSIZ)
    throw std::runtime_error(where + "interface name must have 1.." + std::to_string(IFNAMSIZ - 1) + " characters");
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    const int e = errno;
    if (e == EAFNOSUPPORT)
      throw std::runtime_error(where + "socket(PF_CAN, SOCK_RAW, CAN_RAW) failed: " + errno_text(e) +
                               ": this kernel has no AF_CAN (load it with `modprobe can can-raw`; without "
                               "hardware, test on a virtual bus: `modprobe vcan; ip link add dev vcan0 type "
                               "vcan; ip link set up vcan0`)");
    throw std::runtime_error(where + "socket(PF_CAN, SOCK_RAW, CAN_RAW) failed: " + errno_text(e));
  }
  auto fail = [&](const std::string& what, int e) {
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error(where + what + ": " + errno_text(e));
  };
  const unsigned ifindex = ::if_nametoindex(options_.interface_name.c_str());
  if (ifindex == 0) fail("no such network interface (ip link show; is the CAN driver loaded and the link up?)", errno);

  try {
    set_receive_filter(filter_ids);
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
  const can_err_mask_t err_mask = options_.error_mask != 0 ? options_.error_mask : socketcan_default_error_mask();
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) != 0)
    fail("setsockopt(CAN_RAW_ERR_FILTER)", errno);
  const int on = 1;
  if (::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) != 0) fail("setsockopt(SO_TIMESTAMPNS)", errno);
  if (::setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) != 0) fail("setsockopt(SO_RXQ_OVFL)", errno);
  if (options_.rcvbuf_bytes > 0 &&
      ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &options_.rcvbuf_bytes, sizeof options_.rcvbuf_bytes) != 0)
    fail("setsockopt(SO_RCVBUF)", errno);

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(ifindex);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) fail("bind", errno);
}

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) ::close(fd_);
}

void SocketCanBus::set_receive_filter(std::span<const std::uint32_t> ids) {
  const std::string where = "SocketCAN '" + options_.interface_name + "': receive filter: ";
  if (ids.size() > kCanMaxFilterIds)  // the emulated filter's limit, so both transports agree
    throw std::invalid_argument(where + std::to_string(ids.size()) + " ids, at most " +
                                std::to_string(kCanMaxFilterIds));
  std::vector<can_filter> filters;
  if (ids.empty()) {
    filters.push_back(can_filter{0, 0});  // everything
  } else {
    for (const std::uint32_t id : ids) {
      if (id > CAN_SFF_MASK) throw std::invalid_argument(where + "id " + std::to_string(id) + " > 0x7FF");
      filters.push_back(can_filter{id, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
    }
  }
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                   static_cast<socklen_t>(filters.size() * sizeof(can_filter))) != 0) {
    const int e = errno;
    throw std::runtime_error(where + "setsockopt(CAN_RAW_FILTER): " + errno_text(e));
  }
}

bool SocketCanBus::wait_readable(std::chrono::nanoseconds timeout) noexcept {
  pollfd p{fd_, POLLIN, 0};
  const auto ms = std::chrono::ceil<std::chrono::milliseconds>(timeout).count();
  const int r = ::poll(&p, 1, static_cast<int>(ms < 0 ? 0 : ms));
  return r > 0 && (p.revents & (POLLIN | POLLERR)) != 0;
}

CanBus::RawIo SocketCanBus::write_frame(const ::can_frame& f) noexcept {
  const ssize_t n = ::write(fd_, &f, sizeof f);
  if (n == static_cast<ssize_t>(sizeof f)) return RawIo::kOk;
  // A CAN netdevice with a full TX queue answers ENOBUFS, not EAGAIN.
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) return RawIo::kWouldBlock;
  last_errno_ = n < 0 ? errno : EIO;
  return RawIo::kError;
}

CanBus::RawIo SocketCanBus::read_frame(::can_frame& f, std::int64_t& t_ns) noexcept {
  iovec iov{&f, sizeof f};
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control_.data();
  msg.msg_controllen = control_.size();
  const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK) return RawIo::kWouldBlock;
    last_errno_ = errno;
    return RawIo::kError;
  }
  const std::int64_t mono_now = can_monotonic_ns();
  t_ns = mono_now;
  for (cmsghdr* c = first_cmsg(&msg); c != nullptr; c = next_cmsg(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SO_TIMESTAMPNS) {
      timespec kernel{};
      std::memcpy(&kernel, cmsg_data(c), sizeof kernel);
      timespec real_now{};
      clock_gettime(CLOCK_REALTIME, &real_now);
      // Kernel stamp (CLOCK_REALTIME) moved into CLOCK_MONOTONIC by the current clock offset.
      t_ns = to_ns(kernel) - (to_ns(real_now) - mono_now);
    } else if (c->cmsg_type == SO_RXQ_OVFL) {
      std::uint32_t drops = 0;
      std::memcpy(&drops, cmsg_data(c), sizeof drops);
      counters_.dropped += static_cast<std::uint32_t>(drops - kernel_drops_);
      kernel_drops_ = drops;
    }
  }
  if (n != static_cast<ssize_t>(sizeof f) || (msg.msg_flags & MSG_TRUNC) != 0) return RawIo::kTruncated;
  return RawIo::kOk;
}

}  // namespace dualarm::drivers
