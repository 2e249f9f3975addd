#pragma once
// Scratch that a layer above the state keeps with one system (the CPU
// layer's thread ranges, core/cpu/thread_ranges.hpp), which the system owns
// but does not know: one object of a type the layer names, made on first
// use. Not state: no result depends on it, so a copy of a system starts
// without it (and an assignment drops the old one), and the checkpoint
// does not hold it.
#include <utility>

namespace gp {

class Scratch {
 public:
  Scratch() = default;
  Scratch(const Scratch&) noexcept {}
  Scratch& operator=(const Scratch& other) noexcept {
    if (this != &other) reset();
    return *this;
  }
  Scratch(Scratch&& other) noexcept { take(other); }
  Scratch& operator=(Scratch&& other) noexcept {
    if (this != &other) {
      reset();
      take(other);
    }
    return *this;
  }
  ~Scratch() { reset(); }

  // The object of type T, made now if there is none (or one of another
  // type, which goes). Not for a parallel region: take it before.
  template <class T>
  T& get() {
    if (tag_ != &tag<T>) {
      T* made = new T();
      reset();
      object_ = made;
      destroy_ = [](void* p) { delete static_cast<T*>(p); };
      tag_ = &tag<T>;
    }
    return *static_cast<T*>(object_);
  }
  // The object of type T, or null.
  template <class T>
  const T* find() const {
    return tag_ == &tag<T> ? static_cast<const T*>(object_) : nullptr;
  }
  void reset() noexcept {
    if (object_) destroy_(object_);
    object_ = nullptr;
    destroy_ = nullptr;
    tag_ = nullptr;
  }

 private:
  template <class T>
  static constexpr char tag = 0;  // one address for each type
  void take(Scratch& other) noexcept {
    object_ = std::exchange(other.object_, nullptr);
    destroy_ = std::exchange(other.destroy_, nullptr);
    tag_ = std::exchange(other.tag_, nullptr);
  }
  void* object_ = nullptr;
  void (*destroy_)(void*) = nullptr;
  const char* tag_ = nullptr;
};

}  // namespace gp
