/* commands.h - the subcommands for looking at a transient render, dispatched from
 * apps/ptpb.c: video (MP4 with the time burnt in, side-by-side layouts), profile (a
 * pixel's temporal profile as CSV and plot), streak (the x-t image of one row) and view
 * (a self-contained HTML viewer), backproject (NLOS reconstruction of an nlos capture), sensor (a SPAD model). Each takes the arguments after its name (argv[0] is
 * the first of them) and returns the exit code: 0 done, 2 bad option or input (one
 * message), 1 other failure. User documentation: docs/tools.md. */
#ifndef PTPB_APPS_COMMANDS_H
#define PTPB_APPS_COMMANDS_H

int cmd_video(int argc, char **argv);
int cmd_profile(int argc, char **argv);
int cmd_streak(int argc, char **argv);
int cmd_view(int argc, char **argv);
int cmd_converge(int argc, char **argv);
int cmd_backproject(int argc, char **argv);
int cmd_sensor(int argc, char **argv);

/* Print the --help text of tool command `name` ("video", ...) to stdout and return 0;
 * -1 (printing nothing) when name is not one of them. For `ptpb help NAME`. */
int cmd_tool_help(const char *name);

/* The --help texts. */
extern const char cmd_video_usage[];
extern const char cmd_profile_usage[];
extern const char cmd_streak_usage[];
extern const char cmd_view_usage[];
extern const char cmd_converge_usage[];
extern const char cmd_backproject_usage[];
extern const char cmd_sensor_usage[];

#endif
