// What the CLI does on SIGINT, SIGTERM and SIGHUP: removes every temporary file of an
// unfinished write (io::remove_temporary_files; files on O_TMPFILE file systems have no
// name to remove) and exits with 128 + the signal number (130, 143, 129). A signal the
// process was started with ignored (nohup) stays ignored. On a crash (SIGSEGV, SIGBUS,
// SIGFPE, SIGILL, SIGABRT) it also removes them, then dies of the signal as it would
// have; sanitizer builds keep their own crash reports instead.
#pragma once

namespace eg::cli {

void install_signal_handlers();

}  // namespace eg::cli
