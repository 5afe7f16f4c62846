/* stub of PX4 platforms/common/include/px4_platform_common/module.h: ModuleBase<T> (CRTP; a
 * work-queue module sets _object and _task_id = task_id_is_work_queue in task_spawn) and the
 * PRINT_MODULE_* usage functions */
#pragma once
#include <stdint.h>
#include <px4_platform_common/atomic.h>
#include <px4_platform_common/log.h>

#ifndef MODULE_NAME
#define MODULE_NAME "module"
#endif

template<class T>
class ModuleBase
{
public:
	ModuleBase() = default;
	virtual ~ModuleBase() = default;
	static int main(int argc, char *argv[]);
	virtual int print_status() { return 0; }
	virtual void run() {}
	static bool is_running() { return _task_id != -1; }
protected:
	virtual void request_stop() { _task_should_exit.store(true); }
	bool should_exit() const { return _task_should_exit.load(); }
	static void exit_and_cleanup();
	static T *get_instance() { return _object.load(); }
	static px4::atomic<T *> _object;
	static int _task_id;
	static constexpr const int task_id_is_work_queue = -2;
private:
	px4::atomic_bool _task_should_exit{false};
};

template<class T>
px4::atomic<T *> ModuleBase<T>::_object{nullptr};
template<class T>
int ModuleBase<T>::_task_id = -1;

extern "C" {
void PRINT_MODULE_DESCRIPTION(const char *description);
void PRINT_MODULE_USAGE_NAME(const char *executable_name, const char *category);
void PRINT_MODULE_USAGE_COMMAND_DESCR(const char *name, const char *description);
}
#define PRINT_MODULE_USAGE_COMMAND(name) PRINT_MODULE_USAGE_COMMAND_DESCR(name, nullptr);
#define PRINT_MODULE_USAGE_DEFAULT_COMMANDS() \
	PRINT_MODULE_USAGE_COMMAND("stop"); \
	PRINT_MODULE_USAGE_COMMAND_DESCR("status", "print status info");
